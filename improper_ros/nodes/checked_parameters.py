"""Parameters every node of the package handles alike, whoever declares them and however.

`CheckedParameters` comes first among a node's bases (`class QueueSimNode(CheckedParameters, Node)`).
Every parameter the node declares then, whether through `declare_parameter`, `declare_parameters`,
parameter_declaration.declare or rclpy itself (`use_sim_time`):

- takes an integer where a double is declared (`actor_step_size: 1` in a params file, `-p dt:=1`,
  and live `ros2 param set /mixer actor_step_size 1`), converted before the descriptor's range
  check, so the usual range applies. Users write integers for doubles all the time; rclpy alone
  rejects them as the wrong type.
- checks the value functions registered with `add_value_check` (choices, "an existing file"), at
  start-up and on every change.
- handles an empty list (`-p rates:=[]`, `rates: []`, `ros2 param set ... "[]"`), which rclpy cannot
  hold in a typed array (rcl gives it no type: the parameter would stay uninitialised, a traceback
  on first read): a parameter declared with a placeholder default (`[""]`, `[0.0]`, `[0]`, the
  package's "unset" list) takes it as that placeholder, one declared with a type and no value stays
  unset; any other gets a start-up error naming it (a live change is refused).
- turns a start-up value its descriptor or a check rejects into a StartupParameterError naming the
  node, the parameter, the value and what is allowed (type, range, the descriptor's
  additional_constraints); node_main prints it as one `[FATAL]` line and exits with code 2.

rclpy runs every pre-set callback and concatenates their results, so a node has exactly one: the
one installed here. Nodes validate in their own add_on_set_parameters_callback as usual.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, ParameterValue, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from improper_ros.nodes.rclpy_private import parameter_overrides

# a value check returns None for a good value, else what is wrong with it
ValueCheck = Callable[[Any], "str | None"]

_TYPE_WORDS = {
    ParameterType.PARAMETER_BOOL: "true or false",
    ParameterType.PARAMETER_INTEGER: "an integer",
    ParameterType.PARAMETER_DOUBLE: "a number",
    ParameterType.PARAMETER_STRING: "a string",
    ParameterType.PARAMETER_BYTE_ARRAY: "a list of bytes",
    ParameterType.PARAMETER_BOOL_ARRAY: "a list of true/false",
    ParameterType.PARAMETER_INTEGER_ARRAY: "a list of integers",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "a list of numbers",
    ParameterType.PARAMETER_STRING_ARRAY: "a list of strings",
}
# declared type -> the integer type accepted for it
_WIDENED = {
    ParameterType.PARAMETER_DOUBLE: ParameterType.PARAMETER_INTEGER,
    ParameterType.PARAMETER_DOUBLE_ARRAY: ParameterType.PARAMETER_INTEGER_ARRAY,
}


class StartupParameterError(ValueError):
    """A start-up value that cannot be used; str() is the whole one-line report."""

    def __init__(self, node: str, name: str, value: Any, allowed: str, problem: str = "") -> None:
        self.node, self.name, self.value, self.allowed = node, name, value, allowed
        because = f" ({problem})" if problem else ""
        shown = format_value(value)
        super().__init__(f"{node}: parameter {name} = {shown} is not allowed{because}; allowed: {allowed}")


def format_value(value: Any) -> str:
    """A parameter value as a user would type it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, list | tuple) or hasattr(value, "tolist"):
        return "[" + ", ".join(format_value(v) for v in list(value)) + "]"
    return str(value)


def _number(value: float) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def describe_allowed(descriptor: ParameterDescriptor) -> str:
    """What the descriptor allows: type, range (with step), and its additional constraints."""
    constraints = descriptor.additional_constraints
    if constraints and descriptor.type == ParameterType.PARAMETER_STRING:
        return constraints  # "one of a, b" says it is a string
    words = [_TYPE_WORDS.get(descriptor.type, "a value")]
    ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
    if ranges:
        low, high, step = ranges[0].from_value, ranges[0].to_value, ranges[0].step
        words.append(f"in [{_number(low)}, {_number(high)}]" + (f" in steps of {_number(step)}" if step else ""))
    allowed = " ".join(words)
    return f"{allowed}: {constraints}" if constraints else allowed


def _widened(parameter: Parameter, declared_type: int) -> Parameter:
    """`parameter` as the declared double (array) type when it came as an integer (array)."""
    if _WIDENED.get(declared_type) != parameter.type_.value:
        return parameter
    value = parameter.value
    widened = [float(v) for v in value] if declared_type == ParameterType.PARAMETER_DOUBLE_ARRAY else float(value)
    return Parameter(parameter.name, Parameter.Type(declared_type), widened)


def _is_empty_list(parameter: Parameter) -> bool:
    """rcl types `[]` NOT_SET, rclpy (from a Python []) BYTE_ARRAY."""
    return parameter.type_ in (Parameter.Type.NOT_SET, Parameter.Type.BYTE_ARRAY) and not parameter.value


def _placeholder(default: Any) -> list | None:
    """The package's "unset" list ([""], [0.0], [0]) when `default` is one, else None."""
    is_list = isinstance(default, list | tuple)
    return list(default) if is_list and len(default) == 1 and default[0] in ("", 0) else None


def _declared_type(entry: Sequence[Any], descriptor: ParameterDescriptor) -> int | None:
    """The static type a declare_parameters entry will get, None when dynamically typed."""
    if descriptor.dynamic_typing or len(entry) < 2:
        return None
    second = entry[1]
    if isinstance(second, Parameter.Type):
        return second.value
    if isinstance(second, ParameterValue):
        return second.type
    return None if second is None else Parameter.Type.from_parameter_value(second).value


class CheckedParameters:
    """Node mixin: integers for doubles, value checks, start-up errors that name the parameter."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.add_pre_set_parameters_callback(self._normalise_changes)
        self.add_on_set_parameters_callback(self._run_value_checks)

    # --- registration ------------------------------------------------------------
    def add_value_check(self, name: str, check: ValueCheck) -> None:
        """Check `name`'s value at declaration and on every change (register before declaring)."""
        self._checks()[name] = check

    def _checks(self) -> dict[str, ValueCheck]:
        # also reached from Node.__init__ (use_sim_time), before this class's __init__ body has run
        if "_value_checks" not in self.__dict__:
            self._value_checks: dict[str, ValueCheck] = {}
        return self._value_checks

    # --- declaration ---------------------------------------------------------------
    def declare_parameters(self, namespace: str, parameters: list, ignore_override: bool = False) -> list[Parameter]:
        entries = []
        for entry in parameters:
            entry = tuple(entry)
            name = f"{namespace}.{entry[0]}" if namespace else entry[0]
            descriptor = entry[2] if len(entry) > 2 and entry[2] is not None else ParameterDescriptor()
            entries.append((name, entry, descriptor))
        if not ignore_override:
            self._normalise_overrides(entries)
        try:
            return super().declare_parameters(namespace, parameters, ignore_override)
        except (InvalidParameterTypeException, InvalidParameterValueException) as error:
            raise self._startup_error(entries, error, ignore_override) from None

    def _normalise_overrides(self, entries: list[tuple[str, tuple, ParameterDescriptor]]) -> None:
        # the overrides of --params-file and -p, as rclpy keeps them for declare_parameters to read
        overrides = parameter_overrides(self)
        for name, entry, descriptor in entries:
            declared = _declared_type(entry, descriptor)
            placeholder = _placeholder(entry[1]) if len(entry) > 1 else None
            if placeholder is not None:
                self._placeholders()[name] = placeholder
            if name not in overrides or declared is None:
                continue
            if _is_empty_list(overrides[name]):
                if isinstance(entry[1], Parameter.Type):
                    del overrides[name]  # declared with no value: an empty list leaves it unset
                    continue
                if placeholder is None:
                    shown = ParameterDescriptor(type=declared, integer_range=descriptor.integer_range,
                                                floating_point_range=descriptor.floating_point_range,
                                                additional_constraints=descriptor.additional_constraints)
                    raise StartupParameterError(self.get_name(), name, [], describe_allowed(shown), "an empty list")
                overrides[name] = Parameter(name, value=placeholder)
            else:
                overrides[name] = _widened(overrides[name], declared)

    def _placeholders(self) -> dict[str, list]:
        if "_unset_lists" not in self.__dict__:
            self._unset_lists: dict[str, list] = {}
        return self._unset_lists

    def _startup_error(self, entries: list, error: Exception, ignore_override: bool) -> StartupParameterError:
        failed = error.args[0].rsplit(": ", 1)[-1] if error.args else ""
        for name, entry, descriptor in entries:
            if name != failed:
                continue
            override = None if ignore_override else parameter_overrides(self).get(name)
            value = override.value if override is not None else (entry[1] if len(entry) > 1 else None)
            if isinstance(error, InvalidParameterTypeException):
                given = Parameter.Type.from_parameter_value(value).value
                problem = _TYPE_WORDS.get(given, "a value of another type")
            else:
                reason = str(error).split("Reason: ", 1)[-1].rsplit(": ", 1)[0]
                # the descriptor's own range messages say no more than `allowed`
                problem = reason.removeprefix(f"{name}: ")
                constraints = descriptor.additional_constraints
                # range and step messages, and "... not one of <constraints>", say no more than `allowed`
                descriptor_message = "out of range" in reason or "not a valid step" in reason
                if descriptor_message or (constraints and problem.endswith(constraints)):
                    problem = ""
            return StartupParameterError(self.get_name(), name, value, describe_allowed(descriptor), problem)
        return StartupParameterError(self.get_name(), failed, None, "see the parameter's description", str(error))

    # --- changes -------------------------------------------------------------------
    def _normalise_changes(self, parameters: list[Parameter]) -> list[Parameter]:
        accepted = []
        for parameter in parameters:
            placeholder = self._placeholders().get(parameter.name)
            if placeholder is not None and _is_empty_list(parameter):
                parameter = Parameter(parameter.name, value=placeholder)
            elif self.has_parameter(parameter.name):
                parameter = _widened(parameter, self.describe_parameter(parameter.name).type)
            accepted.append(parameter)
        return accepted

    def _run_value_checks(self, parameters: list[Parameter]) -> SetParametersResult:
        checks = self._checks()
        for parameter in parameters:
            check = checks.get(parameter.name)
            problem = check(parameter.value) if check is not None else None
            if problem:
                return SetParametersResult(successful=False, reason=f"{parameter.name}: {problem}")
        return SetParametersResult(successful=True)

    # --- cross-parameter problems found while building ------------------------------
    def parameter_error(self, name: str, problem: str, allowed: str) -> StartupParameterError:
        """For a node's constructor to raise when `name`'s value fails in use (e.g. with another parameter)."""
        return StartupParameterError(self.get_name(), name, self.get_parameter(name).value, allowed, problem)
