"""The node registry: every tag a tree file may use, how to build it, and its ports.

The registry is explicit: a tag exists only because it was registered here, never through an
import side effect. Leaves are registered with the services they need (injected by keyword,
the ``functools.partial`` idiom); controls and decorators map BehaviorTree.CPP v4 names onto
py_trees composites:

=========================  ============================================================
tag                        py_trees
=========================  ============================================================
``Sequence``               ``Sequence(memory=True)``
``ReactiveSequence``       ``Sequence(memory=False)`` (re-checks earlier children)
``Fallback``               ``Selector(memory=True)``
``ReactiveFallback``       ``Selector(memory=False)`` (higher priorities pre-empt)
``Parallel``               ``Parallel(policy=success_on_all | success_on_one)``
``Inverter``               ``Inverter``
``ForceSuccess``           ``FailureIsSuccess``
``ForceFailure``           ``SuccessIsFailure``
``RetryUntilSuccessful``   ``Retry(num_failures=num_attempts)``
``Repeat``                 ``Repeat(num_success=num_cycles)`` (0: SUCCESS, child not ticked)
``Timeout``                ``Timeout(duration)`` (seconds, not BT.CPP's msec)
``KeepRunningUntilFailure````SuccessIsRunning``
``AlwaysSuccess``          ``behaviours.Success``
``AlwaysFailure``          ``behaviours.Failure``
=========================  ============================================================
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import py_trees

from vgpn_bt.behaviours.ports import Leaf, Param, Port

#: Groot2 node categories.
KINDS = ("Action", "Condition", "Control", "Decorator")


@dataclass(frozen=True)
class NodeType:
    """One registered tag.

    Args:
        tag: the XML element name.
        kind: Action, Condition, Control or Decorator.
        build: ``build(name=..., children=[...], remap={...}, **params) -> Behaviour``.
        ports: blackboard ports (leaves only).
        params: constant attributes.
        description: one line for the model and ``vgpn tree nodes``.
        standard: True for BehaviorTree.CPP built-ins with the same attributes, which Groot2
            already knows (left out of the generated TreeNodesModel).
    """

    tag: str
    kind: str
    build: Callable[..., py_trees.behaviour.Behaviour]
    ports: tuple[Port, ...] = ()
    params: tuple[Param, ...] = ()
    description: str = ""
    standard: bool = False

    @property
    def max_children(self) -> int | None:
        """0 for leaves, 1 for decorators, None (unbounded) for controls."""
        return {"Action": 0, "Condition": 0, "Decorator": 1}.get(self.kind)

    @property
    def min_children(self) -> int:
        return {"Decorator": 1, "Control": 1}.get(self.kind, 0)


class RegistryError(ValueError):
    """A registration that would make tree files ambiguous (duplicate tag, bad kind)."""


class NodeRegistry:
    """Tag -> :class:`NodeType`."""

    def __init__(self) -> None:
        self._types: dict[str, NodeType] = {}

    def register(self, node_type: NodeType) -> None:
        """Add a tag.

        Raises:
            RegistryError: the tag is already registered or the kind is unknown.
        """
        if node_type.tag in self._types:
            raise RegistryError(f"node tag {node_type.tag!r} is already registered")
        if node_type.kind not in KINDS:
            raise RegistryError(f"node kind {node_type.kind!r} is not one of {KINDS}")
        self._types[node_type.tag] = node_type

    def register_leaf(self, cls: type[Leaf], *, tag: str | None = None, **inject: Any) -> None:
        """Register a :class:`Leaf` class; ``inject`` are the services passed to its constructor.

        Args:
            cls: the leaf class (its PORTS, PARAMS, KIND and docstring describe it).
            tag: the XML tag (default: the class name).
            inject: keyword arguments given to every instance (services, executor, clock).
        """

        def build(*, name: str, children: list, remap: dict[str, str], **params: Any) -> Leaf:
            return cls(name=name, remap=remap, **inject, **params)

        self.register(
            NodeType(
                tag=tag or cls.__name__,
                kind=cls.KIND,
                build=build,
                ports=cls.PORTS,
                params=cls.PARAMS,
                description=cls.describe(),
            )
        )

    def get(self, tag: str) -> NodeType | None:
        return self._types.get(tag)

    def tags(self) -> list[str]:
        return sorted(self._types)

    def __iter__(self) -> Iterator[NodeType]:
        return iter(self._types[tag] for tag in sorted(self._types))

    def __contains__(self, tag: str) -> bool:
        return tag in self._types


def _composite(factory: Callable[..., py_trees.behaviour.Behaviour], **fixed: Any) -> Callable:
    def build(*, name: str, children: list, remap: dict[str, str], **params: Any):
        return factory(name=name, children=children, **fixed, **params)

    return build


def _decorator(factory: Callable[..., py_trees.behaviour.Behaviour], **renames: str) -> Callable:
    def build(*, name: str, children: list, remap: dict[str, str], **params: Any):
        arguments = {renames.get(key, key): value for key, value in params.items()}
        return factory(name=name, child=children[0], **arguments)

    return build


class _Repeat(py_trees.decorators.Repeat):
    """py_trees' Repeat with BehaviorTree.CPP v4's zero: ``num_cycles="0"`` succeeds at once
    without ticking the child (py_trees' counts successes up to 0, i.e. repeats forever)."""

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.num_success == 0:
            yield from py_trees.behaviour.Behaviour.tick(self)
        else:
            yield from super().tick()

    def update(self) -> py_trees.common.Status:
        if self.num_success == 0:
            return py_trees.common.Status.SUCCESS
        return super().update()


def _parallel(*, name: str, children: list, remap: dict[str, str], policy: str, synchronise: bool):
    if policy == "success_on_all":
        chosen = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=synchronise)
    else:
        chosen = py_trees.common.ParallelPolicy.SuccessOnOne()
    return py_trees.composites.Parallel(name=name, policy=chosen, children=children)


def _leaf(factory: Callable[..., py_trees.behaviour.Behaviour]) -> Callable:
    def build(*, name: str, children: list, remap: dict[str, str]):
        return factory(name=name)

    return build


def register_builtins(registry: NodeRegistry) -> None:
    """Add the controls, decorators and trivial leaves every tree file may use."""
    composites = py_trees.composites
    decorators = py_trees.decorators
    for tag, factory, memory, text in (
        ("Sequence", composites.Sequence, True, "Children in order; resumes a RUNNING child"),
        ("ReactiveSequence", composites.Sequence, False, "Children in order, re-ticked from "
         "the first every tick"),
        ("Fallback", composites.Selector, True, "First child that does not fail; resumes a "
         "RUNNING child"),
        ("ReactiveFallback", composites.Selector, False, "First child that does not fail, "
         "re-checked from the first every tick (higher priorities pre-empt)"),
    ):
        registry.register(
            NodeType(tag=tag, kind="Control", build=_composite(factory, memory=memory),
                     description=text, standard=True)
        )
    registry.register(
        NodeType(
            tag="Parallel",
            kind="Control",
            build=_parallel,
            params=(
                Param("policy", str, "success_on_all or success_on_one", "success_on_one",
                      ("success_on_all", "success_on_one")),
                Param("synchronise", bool, "success_on_all: stop ticking children that "
                      "succeeded", True),
            ),
            description="Ticks every child each tick; fails when any child fails",
        )
    )
    for tag, factory, params, renames, text, standard in (
        ("Inverter", decorators.Inverter, (), {}, "SUCCESS <-> FAILURE", True),
        ("ForceSuccess", decorators.FailureIsSuccess, (), {}, "FAILURE becomes SUCCESS", True),
        ("ForceFailure", decorators.SuccessIsFailure, (), {}, "SUCCESS becomes FAILURE", True),
        ("KeepRunningUntilFailure", decorators.SuccessIsRunning, (), {},
         "SUCCESS becomes RUNNING", True),
        ("RetryUntilSuccessful", decorators.Retry,
         (Param("num_attempts", int, "failures tolerated before failing", minimum=1),),
         {"num_attempts": "num_failures"}, "Re-runs the child after a failure", True),
        ("Repeat", _Repeat,
         (Param("num_cycles", int, "successes needed (-1 forever, 0 none)", minimum=-1),),
         {"num_cycles": "num_success"}, "Re-runs the child after a success", True),
        ("Timeout", decorators.Timeout,
         (Param("duration", float, "seconds before the child is stopped and fails",
                minimum=0.0),),
         {}, "Fails (stopping the child) after duration seconds", False),
    ):
        registry.register(
            NodeType(tag=tag, kind="Decorator", build=_decorator(factory, **renames),
                     params=params, description=text, standard=standard)
        )
    registry.register(
        NodeType(tag="AlwaysSuccess", kind="Action", build=_leaf(py_trees.behaviours.Success),
                 description="Succeeds", standard=True)
    )
    registry.register(
        NodeType(tag="AlwaysFailure", kind="Action", build=_leaf(py_trees.behaviours.Failure),
                 description="Fails", standard=True)
    )
