"""The four tasks of the paper, each declared as data plus predicates."""

from robosubtask_env.tasks.cleaning import CLEANING
from robosubtask_env.tasks.pick_give import PICK_GIVE
from robosubtask_env.tasks.pick_place import PICK_PLACE
from robosubtask_env.tasks.pick_pour import PICK_POUR

#: Task name -> spec.
TASKS = {spec.name: spec for spec in (PICK_PLACE, PICK_POUR, PICK_GIVE, CLEANING)}


def get_task(name: str):
    """Look up a task spec by name, with a clear error listing the known tasks."""
    try:
        return TASKS[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {', '.join(TASKS)}") from None


__all__ = ["CLEANING", "PICK_GIVE", "PICK_PLACE", "PICK_POUR", "TASKS", "get_task"]
