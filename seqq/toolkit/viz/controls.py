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


def _snapped(current: Any, number: Any, low: float, step: float) -> bool:
    """Whether ``number`` is a slider's rounding of ``current`` to its step (not a move)."""
    if current is None or number == current or not step:
        return False
    grid = low + round((current - low) / step) * step
    return abs(grid - number) <= 1e-9 * max(1.0, abs(number))


@solara.component
def NumberInput(
    label: str,
    value: Any,
    on_value: Callable[[Any], str | None],
    spec: Mapping[str, Any],
    hint: str = "",
    error: str | None = None,
) -> None:
    """A number's label, its value as text to type into, and a slider over ``spec``'s range.

    ``on_value(number)`` returns the model's message for a bad value (None: taken). Typed
    text that is not a number gets the same message as the model's parser gives. A typed
    value stays as typed: the slider, which can only show it rounded to its step, does not
    round it. ``error``: a message the caller keeps for this input (one that depends on other
    inputs, which it clears when they change), shown until it is None.
    """
    typed = solara.use_reactive(_text(value))
    message = solara.use_reactive(None)
    integer = spec["type"] == "SliderInt"
    low, high, step = spec["min"], spec["max"], spec["step"]
    solara.use_effect(lambda: message.set(None), [error])

    def take(number: Any) -> None:
        if _snapped(value, number, low, step):
            return  # the slider drawing a typed value at its step, not the user moving it
        message.value = on_value(number)
        typed.value = _text(number)

    def on_text(text: str) -> None:
        typed.value = text
        try:
            number = int(text) if integer else float(text)
        except ValueError:  # the range too, as the model's own messages say it
            kind = hint or ("an integer" if integer else "a number")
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
        slider(
            label="",
            value=min(max(value, low), high),
            on_value=take,
            min=low,
            max=high,
            step=step,
        )
        shown = message.value or error
        if shown:
            solara.Text(shown, style=ERROR_STYLE, classes=["seqq-error"])
        elif hint:
            solara.Text(hint, style={"font-size": "0.75em", "color": "grey"})


@solara.component
def _TextInput(
    label: str, value: Any, on_value: Callable[[Any], str | None], error: str | None = None
) -> None:
    typed = solara.use_reactive("" if value is None else str(value))
    message = solara.use_reactive(None)
    solara.use_effect(lambda: message.set(None), [error])

    def on_text(text: str) -> None:
        typed.value = text  # what is in the field now, so that emptying it is a change too
        message.value = on_value(text)

    solara.InputText(label=label, value=typed.value, on_value=on_text, continuous_update=False)
    shown = message.value or error
    if shown:
        solara.Text(shown, style=ERROR_STYLE, classes=["seqq-error"])


@solara.component
def ParameterInputs(
    model_class: type, specs: Mapping[str, Any], values: solara.Reactive[dict]
) -> None:
    """An input per entry of ``specs`` (``seqq.toolkit.model_params``), setting ``values``.

    A value is set only when the model accepts it (:func:`check_inputs`). One refused for
    what depends on others (2,000 robots in a 10 x 10 arena) is kept aside with its message,
    and tried again whenever another value is taken: enlarging the arena then takes it, and
    its message goes.
    """
    table: Mapping[str, Param] = model_class.PARAMETERS
    pending = solara.use_reactive({})  # name -> (refused value, its message)

    def setter(name: str) -> Callable[[Any], str | None]:
        def on_value(value: Any) -> str | None:
            candidate = {**values.value, name: value}
            problem = check_inputs(model_class, candidate, name)
            waiting = {k: v for k, v in pending.value.items() if k != name}
            if problem is None:
                for other, (refused, _) in list(waiting.items()):  # now that this one moved
                    retry = {**candidate, other: refused}
                    again = check_inputs(model_class, retry, other)
                    if again is None:
                        candidate = retry
                        del waiting[other]
                    else:
                        waiting[other] = (refused, again)
                values.value = candidate
            elif _checked_alone(model_class, name, value):
                waiting[name] = (value, problem)  # good alone: the others may make room
            pending.value = waiting
            return problem

        return on_value

    for name, spec in specs.items():
        if not isinstance(spec, Mapping) or "type" not in spec:
            continue
        label = spec.get("label", name)
        kind, current = spec["type"], values.value.get(name, spec.get("value"))
        error = pending.value.get(name, (None, None))[1]
        if kind in _SLIDERS:
            hint = describe_range(table[name]) if name in table else ""
            NumberInput(label, current, setter(name), spec, hint, error)
        elif kind == "Select":
            solara.Select(label, value=current, values=spec["values"], on_value=setter(name))
        elif kind == "Checkbox":
            solara.Checkbox(label=label, value=current, on_value=setter(name))
        else:
            _TextInput(label, current, setter(name), error)
        if kind in ("Select", "Checkbox") and error:
            solara.Text(error, style=ERROR_STYLE, classes=["seqq-error"])


def _checked_alone(model_class: type, name: str, value: Any) -> bool:
    """Whether ``value`` passes the table's own check of ``name`` (others aside)."""
    table = model_class.PARAMETERS
    try:
        parsed = from_text(table, {name: value})[name]
        if name in table:
            check_value(table[name], parsed)
    except (TypeError, ValueError):
        return False
    return True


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
