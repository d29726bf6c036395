"""Which candidates left their places during a task: one object moved, not the changes its move causes around it.

A task moves one object, but more than one component can lose its colour between the task's first and last
frame. Pixels of an object of the dirt's colour (the syrup) that are dirt spots at the task's end but were none at
its start stay the object's: no dirt appears during a task, and the syrup's dark body can pass the dirt spot test
in one frame and not in another (split into small dirt-coloured parts; labelled none in the frame it passes). Each rule below explains one such extra change by the object that moved, so that what is left is the
object itself; what none of them explains stays "several candidates" (the grounding then reports it unsettled):

- a **colour variant of the object's family** touching it (a green bottle whose liquid tints its lower part
  teal): the larger is the object;
- a **fragment** (a component under :data:`~skills.grounding.inventory.WHOLE_FRACTION` of its class's largest:
  a blended edge between the object and what stood behind it, a disc's rim fringe the object was put on, a
  highlight, a partner's wrist) when a whole candidate left too: objects leave whole;
- a candidate **hidden** by the moved object: its pixels now show the colour of another candidate that left (the
  object put down in front of it);
- a candidate whose saturation is far further from its colour's than the best fit's (a partner's hand that took
  the object, its skin near the syrup's hue).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from skills.grounding.colours import ColourClasses, hue_distance
from skills.grounding.inventory import Candidate, whole
from skills.grounding.relations import kept_fraction

__all__ = ["left_places"]

#: A candidate has left its place when less than this part of its pixels keep its colour at the task's end.
GONE = 0.5
#: A candidate is hidden by a moved one when at least this part of its lost pixels now show the moved one's colour.
HIDDEN = 0.5
#: Saturation (OpenCV units) beyond the best fit's by which a candidate is no instance of its colour.
SAT_MISS = 30.0
#: A candidate's class is of the dirt's colour when its hue lies this close to the dirt's (OpenCV units; the
#: syrup's 14.1, the dirt's 14.4; the yellow bowl's 11 off, the red cup's 14).
DIRT_LIKE_HUE = 6.0


def left_places(
    cands: Sequence[Candidate],
    last: NDArray[np.int8],
    classes: ColourClasses,
    one_object: Callable[[list[Candidate]], list[Candidate]],
    saturation: Callable[[Candidate], float],
    new_spots: NDArray[np.bool_] | None = None,
) -> list[int]:
    """The indices of ``cands`` (components at the task's start) that left their places by the label image of
    the task's last frame ``last``, after the rules of the module docstring, most gone first (empty: none left).

    ``one_object`` keeps the larger of touching family variants; ``saturation`` is a candidate's median
    saturation at the task's start; ``new_spots`` the dirt spots of the last frame that were none at the start."""
    lost = [1.0 - _kept(c, last, classes, new_spots) for c in cands]
    gone = sorted((i for i, g in enumerate(lost) if g >= GONE), key=lambda i: (-lost[i], i))
    if len(gone) > 1:
        kept = {id(c) for c in one_object([cands[i] for i in gone])}
        gone = [i for i in gone if id(cands[i]) in kept]
    if len(gone) > 1:
        wholes = _wholes(cands)
        if any(i in wholes for i in gone):
            gone = [i for i in gone if i in wholes]
    if len(gone) > 1:
        moved = {cands[i].cls for i in gone}
        gone = [i for i in gone if not _hidden(cands[i], last, moved - {cands[i].cls})]
    if len(gone) > 1:
        miss = {i: abs(saturation(cands[i]) - classes.classes[cands[i].cls].sat) for i in gone}
        best = min(miss.values())
        gone = [i for i in gone if miss[i] <= best + SAT_MISS]
    return gone


def _kept(
    cand: Candidate, last: NDArray[np.int8], classes: ColourClasses, new_spots: NDArray[np.bool_] | None
) -> float:
    """The part of the candidate's pixels still its own at the end (see the module docstring)."""
    cls = classes.classes[cand.cls]
    if new_spots is None or float(hue_distance(np.array(cls.hue), classes.dirt_hue)) > DIRT_LIKE_HUE:
        return kept_fraction(cand, last)
    return float(np.mean((last[cand.mask] == cand.cls) | new_spots[cand.mask]))


def _wholes(cands: Sequence[Candidate]) -> set[int]:
    """Indices of the candidates that are whole objects within their class."""
    out: set[int] = set()
    for cls in {c.cls for c in cands}:
        members = [i for i, c in enumerate(cands) if c.cls == cls]
        kept = {id(c) for c in whole([cands[i] for i in members])}
        out |= {i for i in members if id(cands[i]) in kept}
    return out


def _hidden(cand: Candidate, last: NDArray[np.int8], others: set[int]) -> bool:
    """Whether the candidate's lost pixels now mostly show the colour of one of the ``others`` classes (moved)."""
    seen = last[cand.mask]
    seen = seen[seen != cand.cls]
    return len(seen) > 0 and any(float(np.mean(seen == cls)) >= HIDDEN for cls in others)
