"""Name -> factory registries for every pluggable component, each with typed options.

A component (a field, a variant, a motion or cost model, a partition, an
opening, a map backend, ...) is registered under a name with a factory. The
factory's signature is its options' schema: every keyword parameter but the
ones the engine supplies (the registry's *context*, e.g. ``bounds``) is an
option, typed by its annotation (see :mod:`adaptsamp.options`) and defaulted by
its default. The registry turns that signature into a pydantic model, so a
config is validated, coerced and documented (``adaptsamp schema``,
``adaptsamp list``) from that one place.

A config names a component with a string (``MaxVar``) or a mapping
(``{name: UCB, beta: 4.0, label: UCB4}``); both become a :class:`Component`.
Third-party packages add entries through the entry-point group
``adaptsamp.<kind>s``; code in the same process uses :meth:`Registry.add` or
the :meth:`Registry.register` decorator.
"""

from __future__ import annotations

import difflib
import inspect
import json
import typing
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from importlib import metadata
from typing import Annotated, Any, Generic, TypeVar

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, create_model
from pydantic_core import PydanticCustomError, core_schema

T = TypeVar("T")

ENTRY_POINT_PREFIX = "adaptsamp."
#: Keys of a component mapping that are not options.
RESERVED = ("name", "label")
#: The package that ships the built-in components.
BUILTIN = "adaptsamp"


class UnknownNameError(KeyError):
    """Raised when a registry lookup names nothing registered."""

    def __init__(self, kind: str, name: str, known: list[str], why: str | None = None) -> None:
        if why is not None:
            self.message = f"{kind} {name!r} is not available: {why}"
        else:
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            self.message = f"unknown {kind} {name!r}; known: {', '.join(sorted(known))}{hint}"
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


class PluginWarning(UserWarning):
    """A plugin could not be loaded; the components it does not provide keep working."""


@dataclass(frozen=True)
class Component:
    """A registered component as a config names it.

    Args:
        name: Its registry name.
        options: Its options that differ from their defaults (validated), so
            that an option added later with a default changes nothing.
        label: How results call it; None for :attr:`title`'s default.
    """

    name: str
    options: Mapping[str, Any] = field(default_factory=dict)
    label: str | None = None

    def __hash__(self) -> int:
        return hash((self.name, json.dumps(_plain(dict(self.options)), sort_keys=True), self.label))

    @property
    def title(self) -> str:
        """The label, or the name with its non-default options: ``UCB(beta=4)``."""
        if self.label is not None:
            return self.label
        if not self.options:
            return self.name
        inner = ", ".join(f"{k}={_short(v)}" for k, v in sorted(self.options.items()))
        return f"{self.name}({inner})"

    def to_config(self) -> str | dict[str, Any]:
        """The plain form a config would write: the name alone, or a mapping."""
        if not self.options and self.label is None:
            return self.name
        out: dict[str, Any] = {"name": self.name, **_plain(dict(self.options))}
        if self.label is not None:
            out["label"] = self.label
        return out


def _short(value: Any) -> str:
    if isinstance(value, Component):
        return value.title
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_short(v) for v in value) + "]"
    return str(value)


def _plain(value: Any) -> Any:
    """Tuples as lists and nested components as mappings: what JSON and YAML hold."""
    if isinstance(value, Component):
        return value.to_config()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


#: pydantic settings of every options model: unknown keys and non-finite numbers are errors.
OPTIONS_CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False, arbitrary_types_allowed=True)


def argument_docs(factory: Callable[..., Any]) -> dict[str, str]:
    """Each parameter's description from the ``Args:`` block of a Google-style docstring
    (the class's or ``__init__``'s, for a class)."""
    texts = [inspect.getdoc(factory) or ""]
    if inspect.isclass(factory):
        texts.append(inspect.getdoc(factory.__init__) or "")  # type: ignore[misc]
    docs: dict[str, str] = {}
    for text in texts:
        lines = text.splitlines()
        try:
            start = next(i for i, line in enumerate(lines) if line.strip() == "Args:")
        except StopIteration:
            continue
        name = None
        for line in lines[start + 1 :]:
            if not line.strip():
                continue
            indent = len(line) - len(line.lstrip())
            if indent == 0:
                break  # the next section
            head, sep, rest = line.strip().partition(":")
            if sep and indent <= 4 and head.replace("_", "").isalnum():
                name = head
                docs[name] = rest.strip()
            elif name is not None:
                docs[name] += " " + line.strip()
    return docs


def _signature_fields(
    factory: Callable[..., Any], context: tuple[str, ...], defaults: Mapping
) -> dict[str, Any]:
    """``name -> (type, Field)`` of a factory's keyword parameters but ``context``."""
    target = factory.__init__ if inspect.isclass(factory) else factory  # type: ignore[misc]
    try:
        hints = typing.get_type_hints(target, include_extras=True)
    except Exception:  # a hint that does not resolve (e.g. imported for type checking only)
        hints = {}
    docs = argument_docs(factory)
    fields: dict[str, Any] = {}
    for p in inspect.signature(factory).parameters.values():
        if p.name in context or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.POSITIONAL_ONLY):
            continue
        default = defaults.get(p.name, p.default)
        info = Field(... if default is p.empty else default, description=docs.get(p.name))
        fields[p.name] = (hints.get(p.name, Any), info)
    return fields


def options_model(
    kind: str,
    name: str,
    factory: Callable[..., Any],
    context: tuple[str, ...],
    defaults: Mapping,
    shared: Callable[..., Any] | None = None,
) -> type[BaseModel]:
    """The pydantic model of a factory's options: its keyword parameters but ``context``,
    and those of ``shared`` (the options every component of the kind takes).

    Annotations give the types (unannotated parameters take any value), the
    signature's defaults the defaults, overridden by the registered ``defaults``.
    """
    fields = _signature_fields(factory, context, defaults)
    if shared is not None:
        common = _signature_fields(shared, (), defaults)
        clash = sorted(set(fields) & set(common))
        if clash:
            raise TypeError(
                f"{kind} {name!r}: option {clash[0]!r} is one every {kind} takes "
                f"({shared.__qualname__}); a {kind} cannot declare it again"
            )
        fields.update(common)
    unknown = set(defaults) - set(fields)
    if unknown:
        raise TypeError(f"{kind} {name!r}: defaults for unknown options {sorted(unknown)}")
    model: type[BaseModel] = create_model(  # type: ignore[call-overload]
        f"{kind}:{name}", __config__=OPTIONS_CONFIG, **fields
    )
    return model


@dataclass(frozen=True)
class Entry(Generic[T]):
    """A registered factory, the model of its options, and where it comes from.

    Args:
        name: The registry name.
        factory: Builds the component from its context and options.
        options: The pydantic model of its options (defaults included).
        description: One line for listings.
        source: The distribution that provides it (``adaptsamp`` for built-ins,
            a plugin's package name, or the module that registered it at run time).
        plugin: Whether it comes from an installed package's entry point.
    """

    name: str
    factory: Callable[..., T]
    options: type[BaseModel]
    description: str = ""
    source: str = BUILTIN
    plugin: bool = False

    @property
    def origin(self) -> str:
        """Where it comes from, for messages: `` of plugin package 'p'``, or nothing."""
        return f" of plugin package {self.source!r}" if self.plugin else ""

    def defaults(self) -> dict[str, Any]:
        """Every option that has a default, with it."""
        return {
            k: f.get_default(call_default_factory=True)
            for k, f in self.options.model_fields.items()
            if not f.is_required()
        }

    def validate(self, options: Mapping[str, Any], partial: bool = False) -> dict[str, Any]:
        """Every option, validated and coerced, defaults filled in.

        Args:
            options: The options a config gives.
            partial: Leave required options that are missing out instead of
                failing (they are supplied later, e.g. a field's ``source`` by the sweep).

        Raises:
            pydantic.ValidationError: With one error per bad option, located at its key.
        """
        if not partial:
            return dict(self.options.model_validate(dict(options)))
        errors: list[Any] = []
        out: dict[str, Any] = {}
        fields = self.options.model_fields
        for key, value in options.items():
            if key not in fields:
                errors.append({"type": "extra_forbidden", "loc": (key,), "input": value})
                continue
            try:
                out[key] = _adapter(self.options, key).validate_python(value)
            except ValidationError as err:
                errors.extend(_relocated(e, (key,)) for e in err.errors())
        if errors:
            raise ValidationError.from_exception_data(self.options.__name__, errors)
        return self.defaults() | out

    def minimal(self, resolved: Mapping[str, Any]) -> dict[str, Any]:
        """The options of ``resolved`` that differ from their defaults."""
        defaults = self.defaults()
        return {
            k: v
            for k, v in resolved.items()
            if k not in defaults or _plain(defaults[k]) != _plain(v)
        }


_ADAPTERS: dict[tuple[type[BaseModel], str], TypeAdapter[Any]] = {}


def _adapter(model: type[BaseModel], key: str) -> TypeAdapter[Any]:
    """A validator of one option of ``model`` alone (for partial validation)."""
    if (model, key) not in _ADAPTERS:
        info = model.model_fields[key]
        annotated: Any = Annotated[info.annotation, info]  # type: ignore[name-defined]
        _ADAPTERS[model, key] = TypeAdapter(annotated, config=OPTIONS_CONFIG)
    return _ADAPTERS[model, key]


def _relocated(error: Any, prefix: tuple[Any, ...]) -> Any:
    """A pydantic error as line-error details, its location under ``prefix``."""
    # A custom error keeps the type's name and the already formatted message.
    kind = PydanticCustomError(error["type"], error["msg"].replace("{", "{{").replace("}", "}}"))
    return {"type": kind, "loc": (*prefix, *error["loc"]), "input": error["input"]}


def _one_line(err: BaseException) -> str:
    """An exception's message on one line (a plugin's own errors may span several)."""
    return " ".join(str(err).split()) or type(err).__name__


def _with_close_keys(err: ValidationError, known: list[str]) -> ValidationError:
    """``err`` with each unknown option that is close to a known one saying which
    (``unknown key; did you mean 'speed'?``); its other errors as they were."""
    lines: list[Any] = []
    changed = False
    for e in err.errors():
        close = []
        if e["type"] == "extra_forbidden" and len(e["loc"]) == 1:
            close = difflib.get_close_matches(str(e["loc"][0]), known, n=1)
        if close:
            changed = True
            hint = f"unknown key; did you mean {close[0]!r}?"
            kind = PydanticCustomError("extra_forbidden", hint)
            lines.append({"type": kind, "loc": e["loc"], "input": e["input"]})
        else:
            lines.append(_relocated(e, ()))
    return ValidationError.from_exception_data(err.title, lines) if changed else err


def _from_plugin(err: ValidationError, who: str) -> ValidationError:
    """``err`` with each message saying which plugin's options rejected the value
    (``who``: ``variant 'X' of plugin package 'p'``); nested plugins' errors keep theirs."""
    lines: list[Any] = []
    for e in err.errors():
        message = e["msg"] if "of plugin package" in e["msg"] else f"{e['msg']} ({who})"
        kind = PydanticCustomError(e["type"], message.replace("{", "{{").replace("}", "}}"))
        lines.append({"type": kind, "loc": e["loc"], "input": e["input"]})
    return ValidationError.from_exception_data(err.title, lines)


class Registry(Generic[T]):
    """A dict of name -> factory with typed options (Ax's benchmark registry style).

    Lookups validate a config's options against the entry's options model and
    fill in defaults, so a config never mutates the registry. Third-party
    packages add entries through the entry-point group ``adaptsamp.<kind>s``,
    loaded on the first lookup that needs them; a plugin that fails to load is
    reported once (a :class:`PluginWarning`) and only the names it would have
    provided become unavailable.

    Args:
        kind: What the registry holds, singular (``"field"``); names the
            entry-point group and appears in error messages.
        context: Parameters of the factories that the engine supplies, not the
            config (``("bounds",)`` for fields); they are not options.
        base: The class every component must be (checked when a class is
            registered); None for no check.
        shared: Options every component of the kind takes, as ``(attribute,
            cls)``: the keyword parameters of ``cls`` (typed and defaulted in its
            signature) join every entry's options, and :meth:`build` sets
            ``cls(**their values)`` as that attribute of the built component,
            for the base class to read in one place (the tie rule of every
            variant, say). A factory cannot declare one of them itself.
    """

    def __init__(
        self,
        kind: str,
        context: tuple[str, ...] = (),
        base: type | None = None,
        shared: tuple[str, type] | None = None,
    ) -> None:
        self.kind = kind
        self.context = tuple(context)
        self.base = base
        self.shared = shared
        self._shared_names = tuple(_signature_fields(shared[1], (), {})) if shared else ()
        self._entries: dict[str, Entry[T]] = {}
        self._broken: dict[str, str] = {}
        self._plugins_loaded = False

    @property
    def group(self) -> str:
        """The entry-point group third-party plugins register under."""
        return f"{ENTRY_POINT_PREFIX}{self.kind}s"

    def register(
        self, name: str, description: str = "", **defaults: Any
    ) -> Callable[[Callable[..., T]], Callable[..., T]]:
        """Decorator: register ``factory`` under ``name`` with default options."""

        def decorate(factory: Callable[..., T]) -> Callable[..., T]:
            self.add(name, factory, description=description, **defaults)
            return factory

        return decorate

    def add(
        self,
        name: str,
        factory: Callable[..., T],
        description: str = "",
        source: str | None = None,
        **defaults: Any,
    ) -> None:
        """Register ``factory`` under ``name``; a name can be registered once.

        Args:
            name: The name configs use.
            factory: A class or function; its signature declares the options.
            description: One line for listings (default: the docstring's first line).
            source: Who provides it (default: the factory's top-level package).
            defaults: Defaults that override the signature's (presets such as
                ``Alpha0.25`` of the weighted variant).

        Raises:
            ValueError: If ``name`` is taken or the factory is not the right kind.
        """
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = self._entry(name, factory, description, source, defaults)

    def remove(self, name: str) -> None:
        """Unregister ``name`` (a component registered at run time, e.g. by a test)."""
        del self._entries[name]

    def _entry(
        self,
        name: str,
        factory: Callable[..., T],
        description: str,
        source: str | None,
        defaults: Mapping[str, Any],
    ) -> Entry[T]:
        if not callable(factory):
            raise ValueError(f"{self.kind} {name!r}: {factory!r} is not a class or function")
        if (
            self.base is not None
            and inspect.isclass(factory)
            and not issubclass(factory, self.base)
        ):
            raise ValueError(
                f"{self.kind} {name!r}: {factory.__qualname__} is not a {self.base.__qualname__}"
            )
        if inspect.isclass(factory) and inspect.isabstract(factory):
            missing = ", ".join(sorted(getattr(factory, "__abstractmethods__", ())))
            raise ValueError(
                f"{self.kind} {name!r}: {factory.__qualname__} leaves {missing} abstract"
            )
        if not description:
            description = (inspect.getdoc(factory) or "").split("\n\n")[0].replace("\n", " ")
        if source is None:
            source = getattr(factory, "__module__", "") or "?"
            source = source.split(".")[0]
        shared = self.shared[1] if self.shared is not None else None
        options = options_model(self.kind, name, factory, self.context, defaults, shared)
        return Entry(name, factory, options, description, source)

    def _load_plugins(self, wanted: str | None = None) -> None:
        """Register every entry point of :attr:`group`, once; warn of those that fail.

        Args:
            wanted: The name being looked up: if its plugin is broken the lookup's
                error says so, so it is not also warned of.
        """
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        claimed: dict[str, str] = {}
        for ep in metadata.entry_points(group=self.group):
            package = ep.dist.name if ep.dist is not None else "?"
            problem = self._load_plugin(ep, package, claimed)
            claimed.setdefault(ep.name, package)
            if problem is not None:
                self._broken[ep.name] = problem
        for name, problem in self._broken.items():
            if name != wanted:
                warnings.warn(
                    f"{self.kind} {name!r}: {problem}; the other components keep working",
                    PluginWarning,
                    stacklevel=4,
                )

    def _load_plugin(
        self, ep: metadata.EntryPoint, package: str, claimed: Mapping[str, str]
    ) -> str | None:
        """Register one entry point; a description of what is wrong, if anything."""
        if ep.name in claimed:
            self._entries.pop(ep.name, None)
            return f"packages {claimed[ep.name]!r} and {package!r} both register it"
        if ep.name in self._entries:
            owner = self._entries[ep.name].source
            return (
                f"the plugin of package {package!r} is ignored: the name is already "
                f"taken by {owner!r}"
            )
        try:
            factory = ep.load()
        # Any failure inside a plugin's import is its own, even one that exits.
        except (Exception, SystemExit) as err:
            return (
                f"the plugin of package {package!r} cannot be loaded from {ep.value!r} "
                f"({type(err).__name__}: {_one_line(err)})"
            )
        try:
            entry = self._entry(ep.name, factory, "", package, {})
        except (TypeError, ValueError) as err:
            why = _one_line(err).removeprefix(f"{self.kind} {ep.name!r}: ")
            return (
                f"the plugin of package {package!r} ({ep.value}) is not a usable {self.kind}: {why}"
            )
        self._entries[ep.name] = replace(entry, plugin=True)
        return None

    def entry(self, name: str) -> Entry[T]:
        """The entry registered under ``name``; unknown names list the known ones."""
        if name not in self._entries:
            self._load_plugins(wanted=name)
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownNameError(
                self.kind, name, list(self._entries), self._broken.get(name)
            ) from None

    def component(self, spec: Any, partial: bool = False) -> Component:
        """A :class:`Component` from a config's string or mapping, options validated.

        Raises:
            ValueError: For an unknown name or a malformed spec.
            pydantic.ValidationError: For bad options, located at their keys.
        """
        if isinstance(spec, Component):
            spec = spec.to_config()
        if isinstance(spec, str):
            spec = {"name": spec}
        if not isinstance(spec, Mapping):
            raise ValueError(f"must be a {self.kind} name or a mapping with a name, got {spec!r}")
        name, label = spec.get("name"), spec.get("label")
        if not isinstance(name, str):
            raise ValueError(f"needs a 'name' (a {self.kind} name), got {spec!r}")
        if label is not None and not isinstance(label, str):
            raise ValueError(f"label must be a string, got {label!r}")
        if label is not None and (not label.strip() or not label.isprintable()):
            # A label names the component's rows, lines and files: it must show.
            raise ValueError(f"label must be a non-empty line of printable text, got {label!r}")
        entry = self.entry(name)
        options = {k: v for k, v in spec.items() if k not in RESERVED}
        try:
            resolved = entry.validate(options, partial=partial)
        except ValidationError as err:
            err = _with_close_keys(err, list(entry.options.model_fields))
            if not entry.plugin:
                raise err from None
            raise _from_plugin(err, f"{self.kind} {name!r}{entry.origin}") from None
        return Component(name, entry.minimal(resolved), label)

    def resolve(self, spec: Component | str | Mapping[str, Any]) -> dict[str, Any]:
        """Every option of a component (or a config's spec of one), defaults filled in."""
        component = spec if isinstance(spec, Component) else self.component(spec)
        return self.entry(component.name).validate(component.options)

    def build(self, spec: Component | str | Mapping[str, Any], /, **context: Any) -> T:
        """Call the factory of a component (or a config's spec of one) with the engine's
        ``context`` and its options (the shared ones set on what it built)."""
        component = spec if isinstance(spec, Component) else self.component(spec)
        entry = self.entry(component.name)
        options = entry.validate(component.options)
        shared = {k: options.pop(k) for k in self._shared_names}
        built = entry.factory(**context, **options)
        if self.base is not None and not isinstance(built, self.base):
            raise TypeError(
                f"{self.kind} {component.name!r}{entry.origin} made a "
                f"{type(built).__qualname__}, not a {self.base.__qualname__}"
            )
        if self.shared is not None:
            attribute, cls = self.shared
            setattr(built, attribute, cls(**shared))
        return built

    def names(self) -> list[str]:
        """All registered names, plugins included."""
        self._load_plugins()
        return list(self._entries)

    def entries(self) -> list[Entry[T]]:
        """All entries, plugins included, in registration order."""
        self._load_plugins()
        return list(self._entries.values())

    def problems(self) -> dict[str, str]:
        """Plugins that could not be registered: name -> what is wrong."""
        self._load_plugins()
        return dict(self._broken)

    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        if name not in self._entries:
            self._load_plugins()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())


@dataclass(frozen=True)
class ComponentOf:
    """pydantic marker: a config field ``Annotated[Component, ComponentOf(REGISTRY)]`` takes
    a name or a mapping and validates its options against ``registry``.

    Args:
        registry: The registry of the component's kind.
        default: The name a mapping without ``name`` refers to (its options then
            override that component's defaults); None: a name is required.
        partial: Accept missing required options (they are supplied later).
    """

    registry: Registry[Any]
    default: str | None = None
    partial: bool = False

    def validate(self, spec: Any) -> Component:
        """The :class:`Component` a config's value names."""
        if isinstance(spec, Mapping) and "name" not in spec and self.default is not None:
            spec = {"name": self.default, **spec}
        try:
            return self.registry.component(spec, partial=self.partial)
        except UnknownNameError as err:  # pydantic reports ValueErrors at their location
            raise ValueError(str(err)) from None

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(
            self.validate,
            serialization=core_schema.plain_serializer_function_ser_schema(
                lambda c: c.to_config() if isinstance(c, Component) else c
            ),
        )

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict[str, Any]:
        return component_json_schema(self.registry)


#: Registries whose schema is being made: a component option of the same kind (a
#: variant wrapping a variant) refers to the kind instead of nesting it forever.
_RENDERING: set[str] = set()


def component_json_schema(registry: Registry[Any]) -> dict[str, Any]:
    """JSON schema of a component spec: each name, alone or with its options."""
    if registry.kind in _RENDERING:
        return {
            "anyOf": [
                {"enum": registry.names()},
                {"type": "object", "properties": {"name": {"enum": registry.names()}},
                 "required": ["name"]},
            ],
            "title": registry.kind,
            "description": f"a {registry.kind}: a name, or a mapping with its name and options",
        }  # fmt: skip
    _RENDERING.add(registry.kind)
    try:
        return _component_json_schema(registry)
    finally:
        _RENDERING.discard(registry.kind)


def _component_json_schema(registry: Registry[Any]) -> dict[str, Any]:
    variants: list[dict[str, Any]] = []
    for entry in registry.entries():
        try:
            opts = entry.options.model_json_schema()
        except Exception:  # an option of a type JSON schema cannot describe
            opts = {"properties": {}}
        props = {"name": {"const": entry.name}, "label": {"type": "string"}}
        props.update(opts.get("properties", {}))
        obj: dict[str, Any] = {
            "type": "object",
            "title": f"{registry.kind} {entry.name}",
            "description": f"{entry.description} (from {entry.source})",
            "properties": props,
            "required": ["name", *opts.get("required", [])],
            "additionalProperties": False,
        }
        if "$defs" in opts:
            obj["$defs"] = opts["$defs"]
        variants.append(obj)
        if not opts.get("required"):
            variants.append({"const": entry.name, "description": entry.description})
    return {"anyOf": variants, "title": registry.kind}


@dataclass(frozen=True)
class DynamicSchema:
    """pydantic marker: the field's JSON schema is made when the schema is asked for (so
    that it lists the components registered by then, plugins included).

    Args:
        make: Returns the schema.
    """

    make: Callable[[], dict[str, Any]]

    def __get_pydantic_json_schema__(self, schema: Any, handler: Any) -> dict[str, Any]:
        return self.make()


def patch_json_schema(registry: Registry[Any]) -> dict[str, Any]:
    """JSON schema of a change to a default component: a spec, or options without a name."""
    schema = component_json_schema(registry)
    schema["anyOf"].append(
        {"type": "object", "description": f"options of the default {registry.kind}, changed"}
    )
    schema["anyOf"].append({"type": "null"})
    return schema
