"""The registry of one component kind: name -> entry, built-in and from plugins."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic

from pydantic import ValidationError

from adaptsamp.registry.component import RESERVED, Component, T, UnknownNameError
from adaptsamp.registry.entry import Entry, from_plugin, with_close_keys
from adaptsamp.registry.plugins import ENTRY_POINT_PREFIX, load_plugins
from adaptsamp.registry.signatures import options_model, signature_fields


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
        self._shared_names = tuple(signature_fields(shared[1], (), {})) if shared else ()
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

    def entry(self, name: str) -> Entry[T]:
        """The entry registered under ``name``; unknown names list the known ones."""
        if name not in self._entries:
            load_plugins(self, wanted=name)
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
            err = with_close_keys(err, list(entry.options.model_fields))
            if not entry.plugin:
                raise err from None
            raise from_plugin(err, f"{self.kind} {name!r}{entry.origin}") from None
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
        load_plugins(self)
        return list(self._entries)

    def entries(self) -> list[Entry[T]]:
        """All entries, plugins included, in registration order."""
        load_plugins(self)
        return list(self._entries.values())

    def problems(self) -> dict[str, str]:
        """Plugins that could not be registered: name -> what is wrong."""
        load_plugins(self)
        return dict(self._broken)

    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        if name not in self._entries:
            load_plugins(self)
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())
