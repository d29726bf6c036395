"""Model shapes, masking, dilation schedules and the attention fusion."""

import pytest
import torch

from segmenter.fusion import AttentionFusion
from segmenter.layers import dilation_schedule, receptive_field
from segmenter.models import MODEL_NAMES, ModelConfig, build_model, count_parameters


def small(name: str, dim: int = 12, classes: int = 5) -> ModelConfig:
    return ModelConfig.defaults(name, dim, classes, stages=3, layers=4, channels=8, pg_layers=5)


def test_dilation_schedules():
    assert dilation_schedule("exp", 5) == [1, 2, 4, 8, 16]
    assert dilation_schedule("fib-paper", 6) == [1, 1, 2, 3, 5, 8]
    assert dilation_schedule("fib-release", 6) == [1, 2, 3, 5, 8, 13]
    assert receptive_field(dilation_schedule("exp", 10)) == 2047
    assert receptive_field(dilation_schedule("fib-release", 10)) == 1 + 2 * 231
    with pytest.raises(ValueError, match="unknown dilation"):
        dilation_schedule("fib", 3)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_output_shape_and_padding_invariance(name):
    torch.manual_seed(0)
    model = build_model(small(name)).eval()
    a, b = torch.randn(1, 12, 37), torch.randn(1, 12, 20)
    batch = torch.zeros(2, 12, 37)
    batch[0], batch[1, :, :20] = a[0], b[0]
    batch[1, :, 20:] = 99.0  # garbage in the padding must not leak into real frames
    mask = torch.zeros(2, 1, 37)
    mask[0], mask[1, :, :20] = 1, 1
    with torch.no_grad():
        out = model(batch, mask)
        alone_a = model(a, torch.ones(1, 1, 37))
        alone_b = model(b, torch.ones(1, 1, 20))
    assert out.shape == (3, 2, 5, 37)
    torch.testing.assert_close(out[:, 0], alone_a[:, 0], atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(out[:, 1, :, :20], alone_b[:, 0], atol=1e-5, rtol=1e-4)
    assert (out[:, 1, :, 20:] == 0).all()


def test_model_specific_structure():
    pp = build_model(small("mstcnpp"))
    first = pp.stages[0].layers
    assert [(layer.conv_a.dilation[0], layer.conv_b.dilation[0]) for layer in first] == [
        (16, 1),
        (8, 2),
        (4, 4),
        (2, 8),
        (1, 16),
    ]
    rsn = build_model(small("robosubtasknet"))
    assert [layer.conv_dilated.dilation[0] for layer in rsn.stages[1].layers] == [1, 2, 3, 5]
    assert rsn.stages[0].conv_in.in_channels == rsn.fusion.out_dim == 64  # fused D (projected), not 2D
    ms = build_model(small("mstcn"))
    assert [layer.conv_dilated.dilation[0] for layer in ms.stages[0].layers] == [1, 2, 4, 8]
    assert count_parameters(rsn) > count_parameters(ms)
    with pytest.raises(ValueError, match="channels"):
        ms(torch.zeros(1, 11, 5), torch.ones(1, 1, 5))
    with pytest.raises(ValueError, match="even"):
        build_model(small("robosubtasknet", dim=13))
    with pytest.raises(ValueError, match="unknown model"):
        ModelConfig.defaults("tcn", 4, 2)


def test_attention_fusion_is_a_convex_gate():
    fusion = AttentionFusion(4)
    rgb, flow = torch.randn(2, 4, 9), torch.randn(2, 4, 9)
    x, mask = torch.cat([rgb, flow], 1), torch.ones(2, 1, 9)
    out = fusion(x, mask)
    alpha = fusion.last_alpha
    assert out.shape == (2, 4, 9) and alpha.shape == (2, 4, 9)
    assert ((alpha >= 0) & (alpha <= 1)).all()
    torch.testing.assert_close(out, alpha * rgb + (1 - alpha) * flow)
    with torch.no_grad():
        fusion.gate.weight.zero_()
        fusion.gate.bias.fill_(30.0)
    torch.testing.assert_close(fusion(x, mask), rgb)
    with torch.no_grad():
        fusion.gate.bias.fill_(-30.0)
    torch.testing.assert_close(fusion(x, mask), flow)
    model = build_model(small("robosubtasknet"))
    model(torch.randn(1, 12, 7), torch.ones(1, 1, 7))
    assert model.last_alpha.shape == (1, 64, 7)


def test_projected_fusion_gates_the_stream_projections():
    fusion = AttentionFusion(6, fusion_dim=3)
    x, mask = torch.randn(2, 12, 5), torch.ones(2, 1, 5)
    out = fusion(x, mask)
    assert out.shape == (2, 3, 5) and fusion.last_alpha.shape == (2, 3, 5)
    rgb, flow = fusion.project[0](x[:, :6]), fusion.project[1](x[:, 6:])
    a = fusion.last_alpha
    torch.testing.assert_close(out, a * rgb + (1 - a) * flow)
    assert ModelConfig.defaults("robosubtasknet", 64, 5).fusion_dim == 64
    assert ModelConfig.defaults("mstcn", 64, 5).fusion_dim is None
    raw = build_model(
        ModelConfig.defaults("robosubtasknet", 64, 5, fusion_dim=0, stages=2, layers=3, channels=8)
    )
    projected = build_model(
        ModelConfig.defaults("robosubtasknet", 64, 5, fusion_dim=4, stages=2, layers=3, channels=8)
    )
    assert raw.fusion.project is None and raw.fusion.out_dim == raw.stages[0].conv_in.in_channels == 32
    assert count_parameters(projected) < count_parameters(raw)
    assert projected(torch.randn(1, 64, 9), torch.ones(1, 1, 9)).shape[-1] == 9
    with pytest.raises(ValueError, match="fusion_dim"):
        AttentionFusion(6, fusion_dim=0)
