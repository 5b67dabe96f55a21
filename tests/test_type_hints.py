"""Every public callable of the annotated modules carries complete type hints that resolve.

Walks the ``__all__`` of the modules below (functions, and the public methods, properties,
static and class methods of the exported classes) and checks that every parameter and
the return are annotated and that ``typing.get_type_hints`` resolves them. Names imported
only under ``if TYPE_CHECKING:`` are resolved the way a type checker sees them: the
module's ``TYPE_CHECKING`` imports are executed into the local namespace of the look-up.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import sys
import typing

import pytest

#: The public modules whose ``__all__`` is walked.
MODULES = (
    "ridecore", "ridecore.errors", "ridecore.model", "ridecore.response", "ridecore.actuators",
    "ridecore.signals",
    "vehicle", "vehicle.halfcar", "vehicle.parameters", "vehicle.roads", "vehicle.simulation",
    "passenger_ocp.model", "passenger_ocp.parameters", "passenger_ocp.names",
    "passenger_ocp.linear", "passenger_ocp.frequency", "passenger_ocp.coupling",
    "passenger_ocp.conditions", "passenger_ocp.postural", "passenger_ocp.validity",
    "passenger_ocp.validation", "passenger_ocp.variants", "passenger_ocp.threads",
    "passenger_ocp.compiled", "passenger_ocp.scenarios", "passenger_ocp.report",
    "passenger_ocp.comfort", "passenger_ocp.comfort.iso2631", "passenger_ocp.comfort.index",
    "passenger_ocp.identify",
    "passenger_ocp.studies", "passenger_ocp.studies.spec", "passenger_ocp.studies.runner",
    "passenger_ocp.studies.checkpoint", "passenger_ocp.studies.config",
    "passenger_ocp.studies.metadata", "passenger_ocp.studies.evaluators",
    "passenger_ocp.studies.exceptions",
    "passenger_ocp.plotting", "passenger_ocp.plotting.animation",
    "passenger_ocp.plotting.design", "passenger_ocp.plotting.frequency",
    "passenger_ocp.plotting.style",
    "passenger_ocp.ocp.options", "passenger_ocp.ocp.scenarios", "passenger_ocp.ocp.collocation",
    "passenger_ocp.ocp.auto", "passenger_ocp.ocp.progress", "passenger_ocp.ocp.profile",
    "passenger_ocp.ocp.objectives", "passenger_ocp.ocp.metrics", "passenger_ocp.ocp.seat",
    "passenger_ocp.ocp.suspension", "passenger_ocp.ocp.combined",
    "passenger_ocp.ocp.plants", "passenger_ocp.ocp.transcription", "passenger_ocp.ocp.shooting",
    "passenger_ocp.ocp.frequency", "passenger_ocp.ocp.speed", "passenger_ocp.ocp.result",
    "passenger_ocp.ocp.problem", "passenger_ocp.ocp.solve",
    "passenger_ocp.ocp.multistart", "passenger_ocp.ocp.pareto", "passenger_ocp.ocp.robust",
    "passenger_ocp.control", "passenger_ocp.control.plant", "passenger_ocp.control.weighting",
    "passenger_ocp.control.reduction", "passenger_ocp.control.controller",
    "passenger_ocp.control.skyhook", "passenger_ocp.control.lqr", "passenger_ocp.control.synthesis",
    "passenger_ocp.control.simulation", "passenger_ocp.control.mpc",
    "passenger_ocp.control.codegen",
)

#: Modules (where the callables are defined) not annotated yet: skipped, listed explicitly
#: (none left: every module above is annotated).
#: Of ``passenger_ocp.ocp`` and ``passenger_ocp.control`` only the modules listed in
#: :data:`MODULES` are checked (callables defined in their other modules are skipped).
NOT_YET_ANNOTATED: tuple[str, ...] = (
)

_OUT_OF_SCOPE = ("passenger_ocp.ocp", "passenger_ocp.control")
_PACKAGES = ("ridecore", "vehicle", "passenger_ocp")


def _in_scope(module_name):
    if not module_name.startswith(_PACKAGES):
        return False
    if any(module_name == m or module_name.startswith(m + ".") for m in NOT_YET_ANNOTATED):
        return False
    return module_name in MODULES or not any(
        module_name == m or module_name.startswith(m + ".") for m in _OUT_OF_SCOPE)


def _callables():
    seen, out = set(), []
    for m in MODULES:
        mod = importlib.import_module(m)
        for name in mod.__all__:
            obj = getattr(mod, name)
            found = []
            if inspect.isfunction(obj):
                found.append((name, obj))
            elif inspect.isclass(obj):
                # its own methods and those inherited from the packages' (private) bases
                for klass in obj.__mro__:
                    if not klass.__module__.startswith(_PACKAGES):
                        continue
                    for attr, value in vars(klass).items():
                        if attr.startswith("_") and attr != "__init__":
                            continue
                        if isinstance(value, (staticmethod, classmethod)):
                            value = value.__func__
                        elif isinstance(value, property):
                            value = value.fget
                        if inspect.isfunction(value):
                            found.append((f"{klass.__qualname__}.{attr}", value))
            for qual, fn in found:
                if fn in seen or not _in_scope(fn.__module__):
                    continue
                seen.add(fn)
                out.append((f"{fn.__module__}:{qual}", fn))
    return out


_TC_CACHE: dict = {}


def _type_checking_names(module_name):
    """The names a module imports under ``if TYPE_CHECKING:`` (executed here)."""
    if module_name not in _TC_CACHE:
        mod = sys.modules[module_name]
        tree = ast.parse(inspect.getsource(mod))
        runtime = vars(mod)
        ns = dict(runtime)      # the blocks may use the module's names (stub classes do)
        for node in tree.body:
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                code = compile(ast.Module(body=node.body, type_ignores=[]),
                               mod.__file__, "exec")
                exec(code, ns)  # noqa: S102 - the module's own TYPE_CHECKING block
        _TC_CACHE[module_name] = {k: v for k, v in ns.items()
                                  if not k.startswith("__")
                                  and (k not in runtime or runtime[k] is not v)}
    return _TC_CACHE[module_name]


CALLABLES = _callables()


def test_walk_finds_the_public_api():
    names = {q for q, _ in CALLABLES}
    # a few anchors in each package: the walk did not come back (nearly) empty
    for anchor in ("ridecore.response:TimeResponse.save", "ridecore.model:finite_number",
                   "vehicle.halfcar:HalfCar.simulate", "vehicle.roads:from_csv",
                   "passenger_ocp.parameters:_ParamMethods.from_vector",
                   "passenger_ocp.model:PassengerModel.simulate",
                   "passenger_ocp.ocp.solve:solve", "passenger_ocp.ocp.result:DesignResult.sample",
                   "passenger_ocp.ocp.pareto:pareto_front"):
        assert anchor in names
    assert len(CALLABLES) > 30


@pytest.mark.parametrize("qualname,fn", CALLABLES, ids=[q for q, _ in CALLABLES])
def test_public_callable_is_fully_annotated(qualname, fn):
    sig = inspect.signature(fn)
    params = list(sig.parameters.values())
    missing = [p.name for i, p in enumerate(params)
               if p.annotation is inspect.Parameter.empty
               and not (i == 0 and p.name in ("self", "cls"))]
    if sig.return_annotation is inspect.Signature.empty:
        missing.append("return")
    assert not missing, f"{qualname}: not annotated: {', '.join(missing)}"
    hints = typing.get_type_hints(fn, localns=_type_checking_names(fn.__module__))
    assert "return" in hints
