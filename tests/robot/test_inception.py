"""Model names and shapes follow torchvision's published ``inception_v3`` layout.

The expected names and shapes are written out here from torchvision's source
(``torchvision/models/inception.py``: ``Inception3.__init__`` and the
``InceptionA``-``InceptionE`` blocks) and its printed module tree, not from this
package's code.
"""

from __future__ import annotations

import pytest
import torch

from robot.model.inception import ModelError, build_model, load_pretrained

# (name, shape) pairs from torchvision's inception_v3 (Szegedy et al. 2016, table 1)
TORCHVISION_V3 = {
    "Conv2d_1a_3x3.conv.weight": [32, 3, 3, 3],
    "Conv2d_1a_3x3.bn.weight": [32],
    "Conv2d_1a_3x3.bn.running_var": [32],
    "Conv2d_2a_3x3.conv.weight": [32, 32, 3, 3],
    "Conv2d_2b_3x3.conv.weight": [64, 32, 3, 3],
    "Conv2d_3b_1x1.conv.weight": [80, 64, 1, 1],
    "Conv2d_4a_3x3.conv.weight": [192, 80, 3, 3],
    "Mixed_5b.branch1x1.conv.weight": [64, 192, 1, 1],
    "Mixed_5b.branch5x5_1.conv.weight": [48, 192, 1, 1],
    "Mixed_5b.branch5x5_2.conv.weight": [64, 48, 5, 5],
    "Mixed_5b.branch3x3dbl_3.conv.weight": [96, 96, 3, 3],
    "Mixed_5b.branch_pool.conv.weight": [32, 192, 1, 1],
    "Mixed_5c.branch1x1.conv.weight": [64, 256, 1, 1],
    "Mixed_5c.branch_pool.conv.weight": [64, 256, 1, 1],
    "Mixed_5d.branch1x1.conv.weight": [64, 288, 1, 1],
    "Mixed_6a.branch3x3.conv.weight": [384, 288, 3, 3],
    "Mixed_6a.branch3x3dbl_3.conv.weight": [96, 96, 3, 3],
    "Mixed_6b.branch7x7_1.conv.weight": [128, 768, 1, 1],
    "Mixed_6b.branch7x7_2.conv.weight": [128, 128, 1, 7],
    "Mixed_6b.branch7x7_3.conv.weight": [192, 128, 7, 1],
    "Mixed_6c.branch7x7dbl_1.conv.weight": [160, 768, 1, 1],
    "Mixed_6d.branch7x7dbl_5.conv.weight": [192, 160, 1, 7],
    "Mixed_6e.branch1x1.conv.weight": [192, 768, 1, 1],
    "Mixed_6e.branch7x7dbl_4.conv.weight": [192, 192, 7, 1],
    "Mixed_6e.branch_pool.conv.weight": [192, 768, 1, 1],
    "Mixed_7a.branch3x3_2.conv.weight": [320, 192, 3, 3],
    "Mixed_7a.branch7x7x3_4.conv.weight": [192, 192, 3, 3],
    "Mixed_7b.branch1x1.conv.weight": [320, 1280, 1, 1],
    "Mixed_7b.branch3x3_2a.conv.weight": [384, 384, 1, 3],
    "Mixed_7b.branch3x3_2b.conv.weight": [384, 384, 3, 1],
    "Mixed_7b.branch3x3dbl_1.conv.weight": [448, 1280, 1, 1],
    "Mixed_7c.branch1x1.conv.weight": [320, 2048, 1, 1],
    "Mixed_7c.branch_pool.conv.weight": [192, 2048, 1, 1],
    "fc.weight": [1000, 2048],
    "fc.bias": [1000],
}
# torchvision's inception_v3 has 94 conv layers (each with conv.weight and 5 bn
# entries) plus fc.weight and fc.bias, without AuxLogits: 94 * 6 + 2 = 566 entries.
TORCHVISION_V3_ENTRIES = 566


def shapes(net):
    return {k: list(v.shape) for k, v in net.state_dict().items()}


def test_inception_v3_names_and_shapes_match_torchvision():
    got = shapes(build_model("inception-ri", dropout=0.25, num_classes=1000))
    for name, shape in TORCHVISION_V3.items():
        assert got.get(name) == shape, name
    assert len(got) == TORCHVISION_V3_ENTRIES


def test_inception_s_keeps_stem_mixed_5b_and_an_adapted_mixed_6e():
    got = shapes(build_model("inception-s", dropout=0.25, num_classes=4))
    assert got["Mixed_5b.branch1x1.conv.weight"] == [64, 192, 1, 1]
    # Mixed_6e takes Mixed_5b's 64 + 64 + 96 + 32 = 256 channels
    assert got["Mixed_6e.branch1x1.conv.weight"] == [192, 256, 1, 1]
    assert got["Mixed_6e.branch7x7_1.conv.weight"] == [192, 256, 1, 1]
    assert got["fc.weight"] == [4, 768]  # 4 x 192 channels of InceptionC
    assert not any(k.startswith(("Mixed_5c", "Mixed_6a", "Mixed_6d", "Mixed_7")) for k in got)


def test_outputs_have_the_class_count():
    net = build_model("inception-s", dropout=0.25, num_classes=4).eval()
    assert net(torch.zeros(2, 3, 75, 75)).shape == (2, 4)


def test_inception_pt_loads_a_torchvision_state_dict(tmp_path):
    donor = build_model("inception-ri", dropout=0.25, num_classes=1000)
    state = donor.state_dict()
    state["AuxLogits.fc.weight"] = torch.zeros(1000, 768)  # in torchvision's files; ignored
    path = tmp_path / "inception_v3.pth"
    torch.save(state, path)
    net = build_model("inception-pt", dropout=0.25, num_classes=4, weights=path)
    assert torch.equal(net.state_dict()["Mixed_7c.branch1x1.conv.weight"],
                       donor.state_dict()["Mixed_7c.branch1x1.conv.weight"])
    assert net.fc.weight.shape == (4, 2048)


def test_inception_pt_errors_are_clear(tmp_path):
    with pytest.raises(ModelError, match="needs a local ImageNet weights file"):
        build_model("inception-pt", dropout=0.25)
    with pytest.raises(ModelError, match="no such weights file"):
        build_model("inception-pt", dropout=0.25, weights=tmp_path / "missing.pth")
    bad = {k.replace("Mixed_5b", "Mixed5b"): v
           for k, v in build_model("inception-ri", dropout=0.25,
                                   num_classes=1000).state_dict().items()}
    path = tmp_path / "renamed.pth"
    torch.save(bad, path)
    with pytest.raises(ModelError, match="not torchvision inception_v3 weights: missing"):
        load_pretrained(build_model("inception-ri", dropout=0.25), path)


def test_dropout_placement_is_checked():
    with pytest.raises(ModelError, match="not a stage of inception-s"):
        build_model("inception-s", dropout=0.25, dropout_after=("Mixed_7c",))
    net = build_model("inception-s", dropout=0.25, dropout_after=("Mixed_5b", "avgpool"))
    assert net.split == net.stages.index("Mixed_5b") + 1
