"""The four tasks of the paper, each declared as data plus predicates, and the chain scene that holds them all."""

from robosubtask_env.tasks.chain_scene import CHAIN_SCENE
from robosubtask_env.tasks.cleaning import CLEANING
from robosubtask_env.tasks.pick_give import PICK_GIVE
from robosubtask_env.tasks.pick_place import PICK_PLACE
from robosubtask_env.tasks.pick_pour import PICK_POUR

#: Task name -> spec (the four single tasks).
TASKS = {spec.name: spec for spec in (PICK_PLACE, PICK_POUR, PICK_GIVE, CLEANING)}
#: Scene name -> spec, for scenes whose episodes are chains of those tasks.
SCENES = {CHAIN_SCENE.name: CHAIN_SCENE}


def get_task(name: str):
    """Look up a task (or scene) spec by name, with a clear error listing the known ones."""
    try:
        return TASKS[name] if name in TASKS else SCENES[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {', '.join([*TASKS, *SCENES])}") from None


__all__ = ["CHAIN_SCENE", "CLEANING", "PICK_GIVE", "PICK_PLACE", "PICK_POUR", "SCENES", "TASKS", "get_task"]
