"""Constants shared by the segmenter tests (the task grammar restated as data)."""

from segmenter.synthetic import SynthConfig

LABELS = ("reach", "pick", "move", "pour", "place", "give", "wipe", "retract")
TASKS = {
    "pick_place": ("reach", "pick", "move", "place", "retract"),
    "pick_pour": ("reach", "pick", "move", "pour", "move", "place", "retract"),
    "cleaning": ("reach", "wipe", "retract"),
    "pick_give": ("reach", "pick", "give", "retract"),
}
TINY = SynthConfig(fps=4.0, stream_dim=16, latent_dim=6, noise=0.5, drift=0.2)
