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


def tiny_payload(with_grammar: bool) -> dict:
    """An untrained 2-stage MS-TCN checkpoint payload over LABELS (6 feature channels, sample rate 2); with
    the grammar, the task sequences and minimum durations of 4 frames."""
    import torch

    from segmenter.grammar import transition_mask_from_sequences
    from segmenter.models import ModelConfig, build_model

    mc = ModelConfig.defaults("mstcn", 6, len(LABELS), stages=2, layers=2, channels=8)
    torch.manual_seed(0)
    model = build_model(mc)
    out = {
        "model_config": mc.to_dict(),
        "state_dict": model.state_dict(),
        "classes": list(LABELS),
        "mean": torch.zeros(6),
        "std": torch.ones(6),
        "transition_mask": torch.from_numpy(transition_mask_from_sequences(LABELS, TASKS.values())),
        "sample_rate": 2,
    }
    if with_grammar:
        seqs = {task: [LABELS.index(s) for s in seq] for task, seq in TASKS.items()}
        out.update(task_sequences=seqs, min_durations=[4] * len(LABELS))
    return out
