"""Tiny synthetic datasets shared by the segmenter tests."""

import pytest
from segtest_helpers import LABELS, TASKS, TINY

from segmenter.synthetic import write_synthetic_dataset


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    """12 train, 4 val and 4 test videos of 32 feature channels at 4 steps per second."""
    root = tmp_path_factory.mktemp("tiny")
    write_synthetic_dataset(root, LABELS, TASKS, per_task=5, seed=3, config=TINY)
    return root


@pytest.fixture(scope="session", autouse=True)
def one_torch_thread():
    """Tiny models gain nothing from threads, and oversubscribed cores slow them down many times."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
