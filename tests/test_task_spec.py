"""A task's data: its sub-task sequence and, beside it, the roles each step acts on (checked on creation)."""

from __future__ import annotations

import dataclasses

import pytest

from robosubtask_env.task import Binding
from robosubtask_env.tasks import CLEANING, PICK_GIVE, PICK_PLACE, TASKS


@pytest.mark.parametrize("name", list(TASKS))
def test_each_step_has_its_roles(name: str) -> None:
    spec = TASKS[name]
    assert len(spec.bindings) == len(spec.subtasks)
    for step, binding in zip(spec.subtasks, spec.bindings, strict=True):
        roles = [binding.object, binding.target, *binding.scan]
        assert all(r is None or isinstance(r, str) for r in roles)
        if step == "retract":
            assert binding == Binding()
        else:
            assert binding.object is not None, f"{name}: {step} acts on no role"


def test_a_wrong_number_of_bindings_is_refused() -> None:
    with pytest.raises(ValueError, match="2 step bindings for 3 sub-tasks"):
        dataclasses.replace(CLEANING, bindings=CLEANING.bindings[:2])


def test_a_binding_to_an_unknown_role_is_refused() -> None:
    bindings = (Binding("object", scan=("plate",)), *PICK_PLACE.bindings[1:])
    with pytest.raises(ValueError, match=r"step 'reach' is bound to unknown roles \['plate'\]"):
        dataclasses.replace(PICK_PLACE, bindings=bindings)


def test_the_hand_is_a_role_only_where_the_task_has_one() -> None:
    assert PICK_GIVE.bindings[2] == Binding("object", "hand")
    with pytest.raises(ValueError, match=r"unknown roles \['hand'\]"):
        dataclasses.replace(PICK_GIVE, hand_region=None)
