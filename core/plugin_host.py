"""The plugin host: a pluggy PluginManager with gazeintent's hookspecs, entry points and built-ins.

Order of wiring (as pytest does it): the hookspecs first, then third-party distributions from the
entry-point group ``gazeintent``, then the built-in plugin modules, registered exactly like a third
party's. ``check_pending()`` then fails loudly on a misspelt hook.

Environment:

- ``GAZEINTENT_LOAD_PLUGINS``: comma-separated distribution names whose entry points are loaded
  (unset: all; empty: none — the test suite sets it empty so installed plugins never leak in).
- ``GAZEINTENT_TRACE_HOOKS=1``: log every hook call.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import logging
import os
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import pluggy
from pydantic import ValidationError

from gazeintent import hookspecs
from gazeintent.roles import (
    ROLES,
    Behaviour,
    GazeSource,
    Kinematics,
    MotorDriver,
    Plugin,
    PluginContext,
    Predictor,
    Role,
)

__all__ = ["BUILTIN_MODULES", "PluginError", "PluginHost", "PluginInfo"]

log = logging.getLogger("gazeintent.plugins")

ENTRY_POINT_GROUP = "gazeintent"
BUILTIN_DISTRIBUTION = "gazeintent"
BUILTIN_MODULES: tuple[str, ...] = (
    "gazeintent.plugins.gaze",
    "gazeintent.plugins.predictors",
    "gazeintent.plugins.behaviours",
    "gazeintent.plugins.actuators",
)

_ROLE_HOOKS: dict[Role, str] = {
    "gaze": "gazeintent_gaze_sources",
    "predictor": "gazeintent_predictors",
    "behaviour": "gazeintent_behaviours",
    "kinematics": "gazeintent_kinematics",
    "driver": "gazeintent_motor_drivers",
}
_ROLE_BASES: dict[Role, type[Plugin]] = {
    "gaze": GazeSource,
    "predictor": Predictor,
    "behaviour": Behaviour,
    "kinematics": Kinematics,
    "driver": MotorDriver,
}

P = TypeVar("P", bound=Plugin)


class PluginError(ValueError):
    """A plugin that cannot be found, loaded or configured; the message says what to do."""


@dataclass(frozen=True)
class PluginInfo(Generic[P]):
    """A plugin class found by the host, with the distribution that provides it."""

    name: str
    role: Role
    cls: type[P]
    distribution: str

    @property
    def summary(self) -> str:
        """The first line of the class docstring."""
        return (self.cls.__doc__ or "").strip().splitlines()[0] if self.cls.__doc__ else ""


class PluginHost:
    """Finds plugins by role and builds them with validated params.

    :param load_entry_points: load third-party distributions (subject to ``GAZEINTENT_LOAD_PLUGINS``).
    :param builtins: the built-in plugin modules to register.
    """

    def __init__(
        self, *, load_entry_points: bool = True, builtins: tuple[str, ...] = BUILTIN_MODULES
    ) -> None:
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self._tracing = bool(os.environ.get("GAZEINTENT_TRACE_HOOKS"))
        if self._tracing:
            self.pm.trace.root.setwriter(lambda message: log.info("hook: %s", message.rstrip()))
            self.pm.enable_tracing()
        self._distributions: dict[int, str] = {}
        if load_entry_points:
            self._load_entry_points()
        for module_name in builtins:
            module = importlib.import_module(module_name)
            self.pm.register(module, name=module_name)
            self._distributions[id(module)] = BUILTIN_DISTRIBUTION
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as err:
            raise PluginError(f"a plugin implements a hook that does not exist: {err}") from None
        self._found: dict[Role, dict[str, PluginInfo[Any]]] | None = None

    def _load_entry_points(self) -> None:
        wanted = os.environ.get("GAZEINTENT_LOAD_PLUGINS")
        allowed = None if wanted is None else {n.strip() for n in wanted.split(",") if n.strip()}
        for dist in importlib.metadata.distributions():
            dist_name = dist.metadata["name"] or "?"
            if allowed is not None and dist_name not in allowed:
                continue
            for ep in dist.entry_points:
                if ep.group != ENTRY_POINT_GROUP:
                    continue
                if self.pm.get_plugin(ep.name) is not None or self.pm.is_blocked(ep.name):
                    continue
                try:
                    plugin = ep.load()
                except Exception as err:
                    log.error(
                        "cannot load plugin %r from distribution %s (%s): %s; skipping it",
                        ep.name,
                        dist_name,
                        ep.value,
                        err,
                    )
                    continue
                self.pm.register(plugin, name=ep.name)
                self._distributions[id(plugin)] = dist_name

    # -- finding --------------------------------------------------------------------------------

    def _collect(self) -> dict[Role, dict[str, PluginInfo[Any]]]:
        found: dict[Role, dict[str, PluginInfo[Any]]] = {role: {} for role in ROLES}
        for role, hook_name in _ROLE_HOOKS.items():
            hook = getattr(self.pm.hook, hook_name)
            # built-ins were registered last, so pluggy calls them first: they keep their names
            for impl in reversed(hook.get_hookimpls()):
                dist = self._distributions.get(id(impl.plugin), BUILTIN_DISTRIBUTION)
                if self._tracing:  # called one by one (to know who provides what), so traced here
                    log.info("hook: %s() [%s from %s]", hook_name, impl.plugin_name, dist)
                provided = impl.function() or {}
                for name, cls in provided.items():
                    if not (isinstance(cls, type) and issubclass(cls, _ROLE_BASES[role])):
                        log.error(
                            "%s plugin %r from %s is not a subclass of %s; ignoring it",
                            role,
                            name,
                            dist,
                            _ROLE_BASES[role].__name__,
                        )
                        continue
                    if name in found[role]:
                        log.warning(
                            "%s plugin %r from %s is already provided by %s; keeping the first",
                            role,
                            name,
                            dist,
                            found[role][name].distribution,
                        )
                        continue
                    found[role][name] = PluginInfo(name, role, cls, dist)
        return found

    def available(self, role: Role) -> dict[str, PluginInfo[Any]]:
        """The plugins of ``role`` by name."""
        if self._found is None:
            self._found = self._collect()
        return dict(sorted(self._found[role].items()))

    def get(self, role: Role, name: str) -> PluginInfo[Any]:
        """The plugin ``name`` of ``role``.

        :raises PluginError: naming the available plugins of that role.
        """
        plugins = self.available(role)
        if name not in plugins:
            names = ", ".join(plugins) or "(none installed)"
            raise PluginError(f"no {role} plugin named {name!r}; available {role} plugins: {names}")
        return plugins[name]

    def create(
        self, role: Role, name: str, params: dict[str, Any], context: PluginContext, where: str
    ) -> Any:
        """Build plugin ``name`` of ``role`` with ``params`` validated by its ``Params`` model.

        :param where: the config location of the params, for messages (e.g. ``"[predictor] params"``).
        :raises PluginError: for an unknown plugin, an unknown key or a wrong value (naming the key), or
            a plugin whose constructor fails with ValueError, OSError, RuntimeError or ImportError.
        """
        info = self.get(role, name)
        try:
            validated = info.cls.Params.model_validate(params)
        except ValidationError as err:
            lines = [f"{where}: invalid params for {role} plugin {name!r}"]
            for e in err.errors():
                key = ".".join(str(p) for p in e["loc"]) or "(params)"
                msg = "unknown key (not allowed here)" if e["type"] == "extra_forbidden" else e["msg"]
                lines.append(f"  {key}: {msg}")
            allowed = ", ".join(info.cls.Params.model_fields) or "(none)"
            lines.append(f"  allowed keys: {allowed}")
            raise PluginError("\n".join(lines)) from None
        try:
            return info.cls(validated, context)
        except (ValueError, OSError, RuntimeError, ImportError) as err:
            # a plugin that cannot start (a missing model file, a busy port) says why, with no traceback
            raise PluginError(f"{where}: {role} plugin {name!r} cannot start: {err}") from err

    # -- typed wrappers around the lifecycle hooks ------------------------------------------

    def configured(self, config: Any) -> None:
        """Call ``gazeintent_configured``."""
        self.pm.hook.gazeintent_configured(config=config)

    def node_started(self, node: str, plugin: str) -> None:
        """Call ``gazeintent_node_started``."""
        self.pm.hook.gazeintent_node_started(node=node, plugin=plugin)

    def node_stopped(self, node: str, stats: dict[str, Any]) -> None:
        """Call ``gazeintent_node_stopped``."""
        self.pm.hook.gazeintent_node_stopped(node=node, stats=stats)

    def listing(self) -> dict[str, dict[str, str]]:
        """Plugin name → distribution, by role (the ``gazeintent plugins --json`` shape)."""
        return {role: {n: i.distribution for n, i in self.available(role).items()} for role in ROLES}
