"""The torch port reproduces the frozen graph: compared with an independent numpy evaluation."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vgpn_bt.perception import models
from vgpn_bt.perception.convert import OUTPUT_NODE, GraphMismatch, graph_to_state_dict
from vgpn_bt.perception.estimator import load_network
from vgpn_bt.perception.graph_eval import evaluate_graph
from vgpn_bt.perception.network import HEATMAP_CHANNELS, PAF_CHANNELS
from vgpn_bt.perception.tf_graph import GraphNode, parse_graph_def


@pytest.fixture(scope="module")
def graph_nodes(pose_model) -> list[GraphNode]:
    return parse_graph_def(models.load_graph_bytes(pose_model.path.parent))


@pytest.mark.parametrize("size", [(40, 56), (37, 45)])  # even, and odd ("SAME" asymmetric pads)
def test_torch_port_matches_numpy_graph_evaluation(pose_model, graph_nodes, size):
    rng = np.random.default_rng(7)
    image = rng.uniform(0.0, 255.0, size=(1, *size, 3)).astype(np.float32)
    reference = evaluate_graph(graph_nodes, {"image": image}, OUTPUT_NODE)
    network = load_network(pose_model.path.resolve())
    with torch.inference_mode():
        ported = network(torch.from_numpy(image).permute(0, 3, 1, 2)).permute(0, 2, 3, 1).numpy()
    height, width = -(-size[0] // 8), -(-size[1] // 8)
    assert ported.shape == reference.shape == (1, height, width, HEATMAP_CHANNELS + PAF_CHANNELS)
    assert np.abs(reference).max() > 0.1  # the comparison is not between two zero maps
    assert np.abs(ported - reference).max() <= 1e-4


def test_converter_refuses_a_graph_it_does_not_reproduce(graph_nodes):
    changed = []
    for node in graph_nodes:
        if node.name == "MobilenetV1/Conv2d_2_depthwise/depthwise":
            attrs = {**node.attrs, "strides": [1, 1, 1, 1]}
            node = GraphNode(node.name, node.op, node.inputs, attrs)
        changed.append(node)
    with pytest.raises(GraphMismatch, match="Conv2d_2_depthwise.*strides"):
        graph_to_state_dict(changed)
    swapped = [
        GraphNode(n.name, n.op, (n.inputs[1], n.inputs[0], n.inputs[2]), n.attrs)
        if n.name == OUTPUT_NODE else n
        for n in graph_nodes
    ]  # fmt: skip
    with pytest.raises(GraphMismatch, match="concat_stage7"):
        graph_to_state_dict(swapped)
