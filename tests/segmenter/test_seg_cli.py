"""The segmenter commands end to end on a tiny synthetic dataset (2048 channels, few frames)."""

import argparse
import json
import shutil

import numpy as np
import pytest

from robosubtask import task_grammar
from robosubtask_cli import segmenter_bench_commands, segmenter_commands
from segmenter.data import read_bundle, read_ground_truth, read_mapping, video_stem
from segmenter.metrics import evaluate
from segmenter.postprocess import collapse_repetitions
from segmenter.predictions import HEADER, read_prediction

TINY_ARCH = ["--stages", "2", "--layers", "3", "--channels", "8", "--quiet", "--device", "cpu"]


def run(argv):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    segmenter_commands.register(sub)
    segmenter_bench_commands.register(sub)
    args = parser.parse_args([str(a) for a in argv])
    return args.func(args)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    assert run(["synth-data", "--out", root / "data", "--seed", "2", "--per-task", "3", "--fps", "2"]) == 0
    ck = root / "m.pt"
    assert run(["train", "--data", root / "data", "--model", "robosubtasknet", "--epochs", "2", "--out", ck,
                *TINY_ARCH]) == 0  # fmt: skip
    return root


def test_evaluate_writes_json_and_reference_prediction_files(workdir, capsys):
    data, ck = workdir / "data", workdir / "m.pt"
    out, pdir, plots = workdir / "eval.json", workdir / "pred", workdir / "plots"
    assert run(["evaluate", "--data", data, "--checkpoint", ck, "--json", out, "--predictions", pdir,
                "--plot", plots]) == 0  # fmt: skip
    scores = json.loads(out.read_text())
    assert set(scores) == {"F1@10", "F1@25", "F1@50", "Edit", "Acc", "plans_right", "videos", "input_check"}
    assert (
        0
        <= scores["plans_right"]
        <= scores["videos"]
        == len(read_bundle(data / "splits" / "test.split1.bundle"))
    )
    assert scores["input_check"]["refused"] == 0 and scores["input_check"]["activity"][0] > 0.2
    printed = capsys.readouterr().out
    assert (
        "| overall |" in printed and "| reach |" in printed and "refused as no demonstration: 0/" in printed
    )
    stems = [video_stem(n) for n in read_bundle(data / "splits" / "test.split1.bundle")]
    preds, truths = [], []
    for stem in stems:
        assert (pdir / stem).read_text().startswith(HEADER + "\n")
        preds.append(read_prediction(pdir / stem))
        truths.append(read_ground_truth(data / "groundTruth" / f"{stem}.txt"))
        assert (plots / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
    rescored = evaluate(preds, truths)
    assert rescored == pytest.approx({k: scores[k] for k in rescored})


def test_segment_pair_and_folder(workdir):
    data, ck = workdir / "data", workdir / "m.pt"
    out = workdir / "seg.json"
    stem = video_stem(read_bundle(data / "splits" / "test.split1.bundle")[0])
    assert run(["segment", data / "features" / f"{stem}.npy", "--checkpoint", ck, "--json", out]) == 0
    res = json.loads(out.read_text())[stem]
    assert len(res["frame_labels"]) == len(read_ground_truth(data / "groundTruth" / f"{stem}.txt"))
    assert all(a != b for a, b in zip(res["sequence"], res["sequence"][1:], strict=False))
    assert res["input_problem"] is None and res["activity"] > 0.2  # a video of the training kind
    assert run(["segment", data, "--checkpoint", ck, "--json", out]) == 0
    assert len(json.loads(out.read_text())) == 12
    with pytest.raises((ValueError, FileNotFoundError), match="demo.mp4"):
        run(["segment", workdir / "demo.mp4", "--checkpoint", ck])  # no such video


def test_segment_video_extracts_features_first(workdir):
    import imageio.v2 as imageio

    video = workdir / "clip.mp4"
    frames = [np.full((32, 32, 3), 20 * i, dtype=np.uint8) for i in range(10)]
    imageio.mimsave(video, frames, fps=30, macro_block_size=1)
    # The tiny checkpoint expects 32 channels; the grid extractor gives 2 x 768: the mismatch proves extraction ran.
    with pytest.raises(ValueError, match="1536"):
        run(["segment", video, "--checkpoint", workdir / "m.pt"])


def test_checkpoint_from_another_label_set_is_refused(workdir):
    data = workdir / "renamed"
    shutil.copytree(workdir / "data", data)
    mapping = data / "mapping.txt"
    mapping.write_text(mapping.read_text().replace("retract", "withdraw"))
    with pytest.raises(ValueError, match="mapping.txt"):
        run(["evaluate", "--data", data, "--checkpoint", workdir / "m.pt", "--json", workdir / "x.json"])


def test_grammar_mask_maps_author_names_and_frees_background():
    classes = ["background", "Reach", "Pick", "Move", "Tilt", "Place", "Withdraw"]
    m = task_grammar.grammar_mask(classes)
    i = {c: k for k, c in enumerate(classes)}
    assert m[i["Move"], i["Tilt"]] == 0 and m[i["Tilt"], i["Move"]] == 0
    assert m[i["Reach"], i["Withdraw"]] == 1  # no task goes reach -> retract
    assert m[i["Withdraw"], i["Reach"]] == 1
    assert (m[i["background"]] == 0).all() and (m[:, i["background"]] == 0).all()


def test_benchmark_command(workdir, capsys):
    out = workdir / "bench.json"
    png = workdir / "bench.png"
    assert run(["benchmark-segmenter", "--data", workdir / "data", "--seeds", "1", "--epochs", "1",
                "--no-ablation", "--json", out, "--plot", png, *TINY_ARCH]) == 0  # fmt: skip
    report = json.loads(out.read_text())
    assert list(report["results"]) == ["MS-TCN", "MS-TCN++", "RoboSubtaskNet"]
    for row in report["results"].values():
        assert row["params"] > 0 and row["infer_750_s"] > 0
        assert set(row["mean_std"]) == {"F1@10", "F1@25", "F1@50", "Edit", "Acc"}
    assert "| RoboSubtaskNet |" in capsys.readouterr().out
    assert set(report["example"]["predictions"]) == set(report["results"])
    assert png.read_bytes()[:4] == b"\x89PNG"
    # Scored as segment/run read a video: under the task grammars, so every prediction spells a task.
    assert report["decoding"] == "grammar"
    classes = read_mapping(workdir / "data" / "mapping.txt")
    tasks = {tuple(classes[i] for i in seq) for seq in task_grammar.grammar_sequences(classes).values()}
    for pred in report["example"]["predictions"].values():
        assert tuple(collapse_repetitions(pred)) in tasks


def test_benchmark_model_subset(workdir, capsys):
    out = workdir / "bench_rsn.json"
    data = workdir / "data"
    # An extra held-out split: the first two validation videos under another split name.
    extra = data / "splits" / "heldout.split1.bundle"
    extra.write_text("".join(f"{n}\n" for n in read_bundle(data / "splits" / "val.split1.bundle")[:2]))
    argv = ["benchmark-segmenter", "--data", data, "--seeds", "1", "--epochs", "1", "--json", out]
    assert run([*argv, "--models", "robosubtasknet", "--dilations", "fib-paper", "--fusion-dim", "4",
                "--extra-splits", "heldout", "--decoding", "median", *TINY_ARCH]) == 0  # fmt: skip
    report = json.loads(out.read_text())
    assert report["decoding"] == "median"
    assert list(report["results"]) == ["RoboSubtaskNet", "RoboSubtaskNet CE", "RoboSubtaskNet CE+T-MSE"]
    assert report["extra_videos"] == {"heldout": 2}
    for row in report["results"].values():
        assert set(row["extra"]["heldout"]) == {"F1@10", "F1@25", "F1@50", "Edit", "Acc"}
        assert 0 <= row["runs"][0]["extra"]["heldout"]["Acc"] <= 100
    assert "split heldout: 2 videos" in capsys.readouterr().out
    extra.unlink()
    with pytest.raises(ValueError, match="unknown --models"):
        run([*argv, "--models", "tcn", *TINY_ARCH])
    with pytest.raises(ValueError, match="unknown --variants"):
        run([*argv, "--variants", "RoboSubtaskNet CE,TCN", *TINY_ARCH])


def test_benchmark_variants_by_label_in_order(workdir):
    out = workdir / "bench_variants.json"
    argv = ["benchmark-segmenter", "--data", workdir / "data", "--seeds", "1", "--epochs", "1", "--json", out]
    assert run([*argv, "--variants", "RoboSubtaskNet CE,MS-TCN", *TINY_ARCH]) == 0
    assert list(json.loads(out.read_text())["results"]) == ["RoboSubtaskNet CE", "MS-TCN"]


def _spells_a_chain(sequence, tasks):
    """Whether ``sequence`` is one or more of ``tasks``' sequences in a row."""
    if not sequence:
        return False
    return any(
        list(seq) == sequence[: len(seq)]
        and (len(seq) == len(sequence) or _spells_a_chain(sequence[len(seq) :], tasks))
        for seq in tasks.values()
    )


def test_evaluate_chain_decodes_joined_videos_under_the_chain_grammar(workdir, tmp_path):
    from segtest_helpers import TASKS

    data = tmp_path / "data"
    shutil.copytree(workdir / "data", data)
    stems = [video_stem(n) for n in read_bundle(data / "splits" / "test.split1.bundle")]
    names = []
    for k, (a, b) in enumerate(zip(stems, stems[1:] + stems[:1], strict=True)):  # two tasks in a row
        feats = np.concatenate([np.load(data / "features" / f"{s}.npy") for s in (a, b)], axis=1)
        np.save(data / "features" / f"chain2_{k}.npy", feats)
        labels = [
            *read_ground_truth(data / "groundTruth" / f"{a}.txt"),
            *read_ground_truth(data / "groundTruth" / f"{b}.txt"),
        ]
        (data / "groundTruth" / f"chain2_{k}.txt").write_text("\n".join(labels) + "\n")
        names.append(f"chain2_{k}.txt")
    (data / "splits" / "chains.split1.bundle").write_text("\n".join(names) + "\n")
    out, pdir = tmp_path / "chain.json", tmp_path / "pred"
    argv = ["evaluate", "--data", data, "--checkpoint", workdir / "m.pt", "--split", "chains", "--json", out]
    assert run([*argv, "--chain", "--predictions", pdir]) == 0
    assert json.loads(out.read_text())["videos"] == len(names)
    for name in names:
        pred = read_prediction(pdir / video_stem(name))
        assert len(pred) == len(read_ground_truth(data / "groundTruth" / name))
        assert _spells_a_chain(collapse_repetitions(pred), TASKS), collapse_repetitions(pred)
    with pytest.raises(ValueError, match="leave out --decoding"):
        run([*argv, "--chain", "--decoding", "median"])
