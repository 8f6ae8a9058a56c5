"""The sidebar's inputs: numbers that show their value and can be typed, and the warm start.

Mesa's sliders show no value, and a value outside their range cannot be had. Here every
number shows its value in a text field beside its label, where an exact value may be typed;
the slider below it moves over the page's range (:func:`seqq.toolkit.model_params`). A typed
value is checked as the model checks it (the parameter table, then the model built with it),
and a bad one gets the model's one-line message under the input; the values Reset builds
from stay the last good ones, so Reset never fails.
"""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import solara
from solara.components.file_drop import FileDropZone

from seqq.knowledge import SharedKnowledge
from seqq.params import Param, check_value, describe_range
from seqq.toolkit.app import from_text

__all__ = [
    "ERROR_STYLE",
    "FileChooser",
    "NumberInput",
    "ParameterInputs",
    "WarmStart",
    "check_inputs",
    "upload",
    "warm_start",
]

#: Messages under an input: the model's own one-line text.
ERROR_STYLE = {"color": "#b00020", "font-size": "0.8em", "white-space": "normal"}
_SLIDERS = ("SliderInt", "SliderFloat")


def check_inputs(model_class: type, values: Mapping[str, Any], name: str) -> str | None:
    """The model's message for ``values`` after a change of ``name`` (None: they are good).

    The table's check of the one value first (instant), then the model built from all of
    them, which checks what depends on several (``epsilon_min <= epsilon``, room for the
    team in the arena).
    """
    table = model_class.PARAMETERS
    try:
        parsed = from_text(table, {name: values[name]})[name]
        if name in table:
            check_value(table[name], parsed)
        model_class(**values)
    except (TypeError, ValueError) as exc:
        return str(exc).splitlines()[0]
    return None


def _text(value: Any) -> str:
    return "" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


@solara.component
def NumberInput(
    label: str,
    value: Any,
    on_value: Callable[[Any], str | None],
    spec: Mapping[str, Any],
    hint: str = "",
) -> None:
    """A number's label, its value as text to type into, and a slider over ``spec``'s range.

    ``on_value(number)`` returns the model's message for a bad value (None: taken). Typed
    text that is not a number gets the same message as the model's parser gives.
    """
    typed = solara.use_reactive(_text(value))
    message = solara.use_reactive(None)
    integer = spec["type"] == "SliderInt"

    def take(number: Any) -> None:
        message.value = on_value(number)
        typed.value = _text(number)

    def on_text(text: str) -> None:
        typed.value = text
        try:
            number = int(text) if integer else float(text)
        except ValueError:
            kind = "an integer" if integer else "a number"
            message.value = f"{label} must be {kind}, actual value: {text!r}"
            return
        message.value = on_value(number)

    with solara.Column(gap="0px", classes=["seqq-number"]):
        with solara.Row(gap="6px", style={"align-items": "center"}):
            solara.Text(label, style={"font-size": "0.85em", "flex": "1 1 auto"})
            solara.InputText(
                label="",
                value=typed.value,
                on_value=on_text,
                continuous_update=False,
                style={"max-width": "90px", "flex": "none"},
                classes=["seqq-value"],
            )
        slider = solara.SliderInt if integer else solara.SliderFloat
        low, high = spec["min"], spec["max"]
        slider(
            label="",
            value=min(max(value, low), high),
            on_value=take,
            min=low,
            max=high,
            step=spec["step"],
        )
        if message.value:
            solara.Text(message.value, style=ERROR_STYLE, classes=["seqq-error"])
        elif hint:
            solara.Text(hint, style={"font-size": "0.75em", "color": "grey"})


@solara.component
def _TextInput(label: str, value: Any, on_value: Callable[[Any], str | None]) -> None:
    message = solara.use_reactive(None)

    def on_text(text: str) -> None:
        message.value = on_value(text)

    solara.InputText(label=label, value=value, on_value=on_text, continuous_update=False)
    if message.value:
        solara.Text(message.value, style=ERROR_STYLE, classes=["seqq-error"])


@solara.component
def ParameterInputs(
    model_class: type, specs: Mapping[str, Any], values: solara.Reactive[dict]
) -> None:
    """An input per entry of ``specs`` (``seqq.toolkit.model_params``), setting ``values``.

    A value is set only when the model accepts it (:func:`check_inputs`).
    """
    table: Mapping[str, Param] = model_class.PARAMETERS

    def setter(name: str) -> Callable[[Any], str | None]:
        def on_value(value: Any) -> str | None:
            candidate = {**values.value, name: value}
            problem = check_inputs(model_class, candidate, name)
            if problem is None:
                values.value = candidate
            return problem

        return on_value

    for name, spec in specs.items():
        if not isinstance(spec, Mapping) or "type" not in spec:
            continue
        label = spec.get("label", name)
        kind, current = spec["type"], values.value.get(name, spec.get("value"))
        if kind in _SLIDERS:
            hint = describe_range(table[name]) if name in table else ""
            NumberInput(label, current, setter(name), spec, hint)
        elif kind == "Select":
            solara.Select(label, value=current, values=spec["values"], on_value=setter(name))
        elif kind == "Checkbox":
            solara.Checkbox(label=label, value=current, on_value=setter(name))
        else:
            _TextInput(label, current, setter(name))


def upload(name: str, data: bytes) -> SharedKnowledge:
    """Knowledge from an uploaded file, read and checked as ``SharedKnowledge.load`` does.

    Raises:
        KnowledgeFileError: A bad file, its message naming the file as uploaded.
    """
    safe = Path(name).name or "knowledge.json"
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / safe
        path.write_bytes(data)
        try:
            loaded = SharedKnowledge.load(path)
        except ValueError as exc:
            # the same message, naming the file the user chose rather than the copy
            text = str(exc).replace(repr(str(path)), repr(safe))
            raise type(exc)(text) from None
    loaded.saved = dataclasses.replace(loaded.saved, source=safe)
    return loaded


def warm_start(
    model_class: type, values: Mapping[str, Any], name: str, data: bytes
) -> tuple[dict[str, Any], Any]:
    """The inputs with ``knowledge=`` the uploaded file, and the model built from them.

    Raises:
        KnowledgeFileError: A bad file.
        ValueError: Knowledge the model cannot start from (another kind of table, other
            sectors), with the model's message.
    """
    candidate = {**values, "knowledge": upload(name, data)}
    return candidate, model_class(**candidate)


class _DropOrChoose(FileDropZone):
    """Solara's drop zone with an input to choose the file too (a drop alone is hard to find)."""

    template_file = (__file__, "upload.vue")


@solara.component
def FileChooser(label: str, on_file: Callable[[str, bytes], None]) -> None:
    """A file to drop here or to choose; ``on_file(name, data)`` once it has arrived.

    The wiring of ``solara.FileDrop`` (its private ``_FileDrop``), around
    :class:`_DropOrChoose`.
    """
    info, set_info = solara.use_state(None)
    files, set_files = solara.use_state(None)
    zone = _DropOrChoose.element(label=label, on_file_info=set_info, multiple=False)

    def wire() -> None:
        if info:
            real = solara.get_widget(zone)
            real.version += 1  # as solara.FileDrop does: its observers were cleared
            real.reset_stats()
            set_files(real.get_files())

    solara.use_effect(wire, [info])

    def read(cancel: Any) -> None:
        if files:
            (file,) = files
            on_file(file["name"], file["file_obj"].read())  # in chunks, from the browser

    # not cancelled by tracing: the page re-renders while the file is read and checked
    result = solara.use_thread(read, [files], intrusive_cancel=False)
    if result.error:
        raise result.error


@solara.component
def WarmStart(model: solara.Reactive, values: solara.Reactive[dict], model_class: type) -> None:
    """Drop a knowledge file: the model starts from it, and so does every Reset after.

    The file is checked as ``model.knowledge.save`` files are, and the model is built with
    it as ``knowledge=`` (the same compatibility checks as the Python API); a bad file or an
    incompatible one gets its message here.
    """
    message = solara.use_reactive(None)
    knowledge = values.value.get("knowledge")

    def on_file(name: str, data: bytes) -> None:
        try:
            candidate, built = warm_start(model_class, values.value, name, data)
        except (TypeError, ValueError) as exc:
            message.value = str(exc).splitlines()[0]
            return
        message.value = None
        values.value = candidate
        model.value = built

    def forget() -> None:
        message.value = None
        values.value = {**values.value, "knowledge": None}

    FileChooser("or drop a knowledge file (JSON) here", on_file)
    if isinstance(knowledge, SharedKnowledge):
        rules, targets = len(knowledge.rules), len(knowledge.targets)
        with solara.Row(style={"align-items": "center"}):
            solara.Text(
                f"Warm start from {knowledge.saved.source}: {rules} rules, {targets} targets "
                "(Reset starts from it again)",
                style={"font-size": "0.85em"},
                classes=["seqq-warm"],
            )
            solara.Button("Forget", on_click=forget, small=True, text=True)
    if message.value:
        solara.Text(message.value, style=ERROR_STYLE, classes=["seqq-error"])
