"""Ground a decoded chain in its demonstration's pixels: which instance each task's arguments name.

Per task (its frame span [start, end) and per-frame sub-task labels), from a handful of frames:

- the **object** the hand took (``pick_place.object``, ``pick_pour.source``, ``pick_give.object``): of the
  candidates the argument allows (colour components standing on the table at the task's start), the one whose
  pixels are gone from its place at the task's end (the hand is back at rest then); it must be the only one
  gone, and its colour must be one instance's in the catalogue and one component's in the first frame;
- the **coaster** it was released on (``pick_place.target``, ``pick_pour.place``): the disc (first frame's
  components, none larger than :data:`DISC_PIXELS`) covered between the task's start and end, checked against
  the disc nearest where the object now stands (its pixels, not a resting sleeve of its colour:
  :mod:`skills.grounding.alike`);
- the **container** poured into (``pick_pour.target``): the one whose region gained the liquid's colour (and
  showed none at the task's start: an earlier pour's liquid keeps moving and shows more of itself), else
  the one whose rim (raised, :func:`~skills.grounding.relations.rim`) is nearest the tilted bottle's mouth in the
  middle of the pour (the bottle's pixels, not a sleeve of its colour: :mod:`skills.grounding.alike`, nor
  anything of its colour that stood there at the task's start: :data:`STILL_GROW`);
- the **patch** wiped (``cleaning.patch``): of the first frame's dirt spots, grouped into the catalogue's
  patches from the image's left, the group that lost its spots (:mod:`skills.grounding.wiped`); where no look
  at the spots settles it, the side the mop's pad wiped on against the other patch
  (:mod:`skills.grounding.mop_wipe`).

What the frames do not settle is returned as unsettled with the reason, never guessed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from skills.grounding.alike import look_alike
from skills.grounding.catalogue import Catalogue, default_catalogue
from skills.grounding.colours import hue_distance
from skills.grounding.frames import FrameSource
from skills.grounding.inventory import Candidate, scaled_pixels, whole
from skills.grounding.mop_wipe import ground_by_wipe, wipe_frames
from skills.grounding.moved import left_places
from skills.grounding.reader import FrameReader
from skills.grounding.relations import (
    bottle_mouth,
    carried_blob,
    grow,
    kept_fraction,
    rim,
)
from skills.grounding.result import ChainGrounding, TaskGrounding
from skills.grounding.wiped import ground_patch

__all__ = ["ground_chain"]

#: A coaster was covered when its visible part dropped by at least this much.
COVERED = 0.25
#: With no coaster covered, the object was put on none seen when the nearest one's centre lies more than this
#: many of its radii from where it stands; the coaster is then the one of the allowed that no pixel shows (a
#: white one on a white table), if exactly one is (a coaster put on: 0.2 radii; on an unseen one: 10.7).
PUT_FAR = 3.0
#: A component of a coaster's colour larger than this (pixels at the reference size; a whole coaster is 60-100)
#: is no coaster: on a lamp-lit white heldout table the white class takes the table's lit part (4615 pixels), and
#: the white coaster on it, then "seen", could not be the one no pixel shows.
DISC_PIXELS = 400
#: A container received the liquid when this many of its pixels (at the reference size) turned its colour; one
#: that shows any at the task's start (an earlier pour's, still settling) is left to the bottle's mouth.
LIQUID_PIXELS = 3
#: Another component of a candidate's class is a second candidate of its colour when its median hue and
#: saturation lie this close to the candidate's (OpenCV units): two bottles of one colour do, a resting hand
#: whose skin falls in the class's range does not.
SAME_HUE, SAME_SAT = 6.0, 30.0
#: The pour target is the container whose rim is nearest the tilted bottle's mouth by at least this many pixels more than
#: the next one.
MOUTH_MARGIN = 1.0
#: Pixels of the poured bottle's colour at the task's start, grown by this many, are not the bottle held tilted.
STILL_GROW = 1
#: The argument naming the carried object, per task; the coaster it is released on; the pour target.
OBJECT_ARG = {"pick_place": "object", "pick_pour": "source", "pick_give": "object"}
COASTER_ARG = {"pick_place": "target", "pick_pour": "place"}
#: The labels whose middle frame is a task's pick / pour evidence.
PICK_LABEL, POUR_LABEL = "pick", "pour"


def _run(labels: Sequence[str], start: int, end: int, name: str) -> tuple[int, int] | None:
    """The first run of ``name`` in labels[start:end]."""
    idx = [k for k in range(start, end) if labels[k] == name]
    if not idx:
        return None
    a = idx[0]
    b = a
    while b + 1 < end and labels[b + 1] == name:
        b += 1
    return a, b + 1


def _name(reader: FrameReader, cand: Candidate, allowed: Sequence[str], frame: int) -> tuple[str | None, str]:
    """The instance a candidate (a component of ``frame``) is, or (None, why not)."""
    cls = reader.classes.classes[cand.cls]
    names = [n for n in cls.instances if n in allowed]
    colour = "/".join(cls.instances)
    if len(names) != 1:
        return None, f"{len(names)} instances of the colour of {colour} may be meant: {', '.join(names)}"
    own = reader.colour(frame, cand.mask)
    seen = 0
    for other in whole(reader.first_of(cand.cls)):
        hue, sat = reader.colour(0, other.mask)
        seen += bool(hue_distance(np.array(hue), own[0]) <= SAME_HUE and abs(sat - own[1]) <= SAME_SAT)
    if seen > len(cls.instances):
        return None, (
            f"{seen} candidates of the colour of {colour} on the table where the scene has {len(cls.instances)}: "
            "which one the hand took is not told by colour"
        )
    return names[0], ""


def _ground_object(
    reader: FrameReader, task: str, arg: str, start: int, end: int, labels: Sequence[str], out: TaskGrounding
):
    allowed = reader.catalogue.options(task, arg)
    cands = reader.candidates(start, allowed)
    if not cands:
        out.unsettled[arg] = f"no candidate ({', '.join(allowed)}) seen on the table at frame {start}"
        return None
    gone = left_places(
        cands,
        reader.labels(end - 1),
        reader.classes,
        reader.one_object,
        lambda c: reader.colour(start, c.mask)[1],
        reader.spots(end - 1) & ~reader.spots(start),
    )
    if not gone:
        out.unsettled[arg] = f"no candidate left its place between frames {start} and {end - 1}"
        return None
    if len(gone) > 1:
        a, b = (reader.classes.classes[cands[i].cls].instances[0] for i in gone[:2])
        out.unsettled[arg] = f"several candidates left their places ({a}, {b}, ...)"
        return None
    cand = cands[gone[0]]
    name, why = _name(reader, cand, allowed, start)
    pick = _run(labels, start, end, PICK_LABEL)
    frame = (pick[0] + pick[1]) // 2 if pick else start
    if name is None:
        out.unsettled[arg] = why
    else:
        out.args[arg] = name
        out.evidence[arg] = reader.evidence(frame, cand.centre)
    return cand


def _ground_coaster(
    reader: FrameReader,
    task: str,
    arg: str,
    start: int,
    end: int,
    carried: Candidate | None,
    out: TaskGrounding,
):
    allowed = reader.catalogue.options(task, arg)
    discs = [
        d for d in reader.candidates(0, allowed) if d.n_pixels <= scaled_pixels(DISC_PIXELS, reader.shape)
    ]
    if not discs:
        out.unsettled[arg] = "no coaster seen on the table"
        return
    first, last = reader.labels(start), reader.labels(end - 1)
    drop = [kept_fraction(d, first) - kept_fraction(d, last) for d in discs]
    order = np.argsort(drop)[::-1]
    best = int(order[0])
    put = None
    if carried is not None:
        sleeve = look_alike(carried, first, reader.frame(start), last, reader.frame(end - 1), resting=True)
        put = carried_blob(carried, last, sleeve)
    dist = (
        [np.hypot(d.centre[0] - put.bottom[0], d.centre[1] - put.bottom[1]) for d in discs]
        if put is not None
        else []
    )
    near = int(np.argmin(dist)) if dist else None
    xy = None
    if drop[best] < COVERED:
        if near is None or put is None:
            out.unsettled[arg] = "no coaster was covered and the object is not seen where it was put"
            return
        if dist[near] > PUT_FAR * np.sqrt(discs[near].n_pixels / np.pi):
            (name, why), xy = _unseen(reader, allowed, discs), put.bottom
        best = near
    elif len(order) > 1 and drop[int(order[1])] >= COVERED and near is not None:
        best = near
    if xy is None:
        (name, why), xy = _name(reader, discs[best], allowed, 0), discs[best].centre
    if name is None:
        out.unsettled[arg] = why
        return
    out.args[arg] = name
    out.evidence[arg] = reader.evidence(end - 1, xy)


def _unseen(reader: FrameReader, allowed: Sequence[str], discs: list[Candidate]) -> tuple[str | None, str]:
    """The object was put on no coaster seen: the one allowed coaster no pixel shows (see :data:`PUT_FAR`)."""
    seen = {c.cls for c in discs}
    unseen = [n for n in allowed if reader.classes.class_of[n] not in seen]
    if len(unseen) != 1:
        return None, f"the object was put where no coaster is seen, and {len(unseen)} are unseen"
    return unseen[0], ""


def _ground_container(
    reader: FrameReader,
    start: int,
    end: int,
    labels: Sequence[str],
    carried: Candidate | None,
    out: TaskGrounding,
):
    arg = "target"
    allowed = reader.catalogue.options("pick_pour", arg)
    cups = reader.candidates(start, allowed)
    if not cups:
        out.unsettled[arg] = "no container seen on the table"
        return
    pour = _run(labels, start, end, POUR_LABEL)
    mid = (pour[0] + pour[1]) // 2 if pour else (start + end) // 2
    best = None
    liquid = reader.classes.liquid
    if liquid is not None:
        first, last = reader.labels(start), reader.labels(end - 1)
        boxes = [_box(c.mask) for c in cups]
        # Liquid there at the start is an earlier pour's, still moving: what more of it shows is no new pour.
        gain = [
            int(np.count_nonzero(last[b] == liquid)) if not np.any(first[b] == liquid) else 0 for b in boxes
        ]
        order = np.argsort(gain)[::-1]
        least = scaled_pixels(LIQUID_PIXELS, reader.shape)
        if gain[int(order[0])] >= least and (len(order) == 1 or gain[int(order[1])] < least):
            best = int(order[0])
    if best is None and carried is not None:
        sleeve = look_alike(
            carried, reader.labels(start), reader.frame(start), reader.labels(mid), reader.frame(mid)
        )
        # The bottle held tilted is away from everything of its colour at the task's start: what stood still
        # (a mop's pad of the bottle's colour under a heldout light) is not it.
        still = grow(reader.labels(start) == carried.cls, scaled_pixels(STILL_GROW, reader.shape))
        held = carried_blob(carried, reader.labels(mid), still if sleeve is None else sleeve | still)
        mouth = None if held is None else bottle_mouth(held, reader.frame(start), reader.frame(mid), carried)
        if mouth is not None:
            gap = [float(np.hypot(*(np.subtract(rim(c), mouth)))) for c in cups]
            order = np.argsort(gap)
            if len(order) == 1 or gap[int(order[1])] - gap[int(order[0])] >= MOUTH_MARGIN:
                best = int(order[0])
    if best is None:
        out.unsettled[arg] = (
            "no container received the liquid, and the bottle's mouth is not seen nearer one container"
        )
        return
    name, why = _name(reader, cups[best], allowed, start)
    if name is None:
        out.unsettled[arg] = why
        return
    out.args[arg] = name
    out.evidence[arg] = reader.evidence(mid, cups[best].centre)


def _box(mask: NDArray[np.bool_]) -> tuple[slice, slice]:
    ys, xs = np.nonzero(mask)
    return slice(int(ys.min()), int(ys.max()) + 1), slice(int(xs.min()), int(xs.max()) + 1)


def ground_chain(
    frames: FrameSource,
    tasks: Sequence[str],
    spans: Sequence[tuple[int, int]],
    labels: Sequence[str],
    catalogue: Catalogue | None = None,
) -> ChainGrounding:
    """Ground each task of a decoded chain in the demonstration's frames (see the module docstring).

    Args:
        frames: the video's frames by index (:class:`~skills.grounding.frames.FrameSource`).
        tasks: the decoded tasks, in order; ``spans`` their frame spans [start, end); ``labels`` the decoded
            per-frame sub-task labels.
        catalogue: the scene's instances (default: the chain scene's).

    Raises:
        ValueError: tasks and spans of different lengths, a span outside the labels or frames, an unknown task,
            or a frame that is not an RGB image.
    """
    t0 = time.process_time()
    catalogue = catalogue or default_catalogue()
    if len(tasks) != len(spans):
        raise ValueError(f"{len(tasks)} tasks but {len(spans)} spans")
    n = len(frames)
    if len(labels) != n:
        raise ValueError(f"{len(labels)} labels for {n} frames")
    for i, (s, e) in enumerate(spans):
        if not 0 <= s < e <= n:
            raise ValueError(f"task {i}: span [{s}, {e}) outside the video's {n} frames")
    for t in tasks:
        catalogue.args_of(t)
    if hasattr(frames, "prefetch"):
        wanted = {0}
        for s, e in spans:
            wanted |= {s, e - 1}
            for name in (PICK_LABEL, POUR_LABEL):
                run = _run(labels, s, e, name)
                if run:
                    wanted.add((run[0] + run[1]) // 2)
        for t, (s, e) in zip(tasks, spans, strict=True):
            if t == "cleaning":
                wanted.update(wipe_frames(labels, s, e))
        frames.prefetch(sorted(wanted))
    reader = FrameReader(frames, catalogue)
    out = []
    for task, (s, e) in zip(tasks, spans, strict=True):
        g = TaskGrounding(task, dict.fromkeys(catalogue.args_of(task)))
        carried = None
        if task in OBJECT_ARG:
            carried = _ground_object(reader, task, OBJECT_ARG[task], s, e, labels, g)
        if task in COASTER_ARG:
            _ground_coaster(reader, task, COASTER_ARG[task], s, e, carried, g)
        if task == "pick_pour":
            _ground_container(reader, s, e, labels, carried, g)
        if task == "cleaning":
            ground_patch(reader, s, e, g)
        out.append(g)
    ground_by_wipe(reader, spans, labels, out)
    return ChainGrounding(out, time.process_time() - t0)
