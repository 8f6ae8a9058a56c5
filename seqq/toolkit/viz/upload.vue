<!-- Solara's file_drop.vue (solara.FileDrop), with an input to choose the file as well. -->
<template>
  <div ref="dropzone" class="solara-file-drop" effectAllowed="move">
    <input type="file" accept=".json,.gz,application/json,application/gzip" @change="picked"
           style="display: block; margin-bottom: 4px" />
    <template v-if="file_info && file_info.length > 0">
      <template v-if="multiple">
        <div v-for="file in file_info">
          {{ file.name }}
        </div>
      </template>
      <template v-else>
        {{ file_info[0].name }}
      </template>
    </template>
    <template v-else>
      {{ label }}
    </template>
  </div>
</template>

<script>
module.exports = {
  mounted() {
    this.chunk_size = 1 * 1024 * 1024;
    this.$refs.dropzone.addEventListener('dragover', event => {
      event.preventDefault();
    });

    this.$refs.dropzone.addEventListener('drop', async event => {
      event.preventDefault();
      const items = await Promise.all([...event.dataTransfer.items]);
      const files = items.map(i => i.webkitGetAsEntry())
      const fileHolders = files.filter(f => f.isFile)
      const nativeFilesPromises = fileHolders.map(fileHolder => new Promise((rs, rj) => fileHolder.file(rs, rj)))
      const nativeFiles = await Promise.all(nativeFilesPromises)

      this.native_file_info = nativeFiles
      this.file_info = this.native_file_info.map(
        ({name, size}) => ({
          name,
          isFile: true,
          size,
        }));
    });
  },
  methods: {
    picked(event) {
      this.native_file_info = [...event.target.files];
      this.file_info = this.native_file_info.map(({name, size}) => ({name, isFile: true, size}));
    },
    jupyter_clear() {
      this.native_file_info = [];
      this.file_info = [];
    },
    jupyter_read(chunk) {
      const {id, file_index, offset, length} = chunk;
      let to_do = length;
      let sub_offset = offset;

      (async () => {
        while (to_do > 0) {
          const sub_length = Math.min(to_do, this.chunk_size);

          const file = this.native_file_info[file_index];
          const blob = file.slice(sub_offset, sub_offset + sub_length);
          const buff = await blob.arrayBuffer();

          const msg = {id, file_index, offset: sub_offset, length: sub_length}
          this.upload(msg, [buff]);

          to_do -= sub_length
          sub_offset += sub_length
        }
      })();
    }
  }
}
</script>

<style id="seqq-file-drop">
.solara-file-drop {
  min-height: 64px;
  border: 1px dashed gray;
  margin: 8px 0;
  padding: 8px;
  overflow: auto;
}
</style>
