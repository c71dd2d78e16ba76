"""Export the HL actor (input normalization, LSTM, sigmoid-bounded mean) as a plain torch module,
TorchScript and ONNX, for deployment loops that do not import TorchRL.

DeployedActor.forward(obs (B, obs_dim), h (layers, B, hidden), c (layers, B, hidden)) ->
(action (B, act_dim), h, c): the deterministic (mean) action of the trained actor, which the
training code reads as "loc". A new episode starts from h = c = 0 (what TorchRL's primer does on
reset). Normalization statistics are frozen at export time.
"""

from pathlib import Path

import torch
from torch import nn

from tsl_rl.policy import parts


class DeployedActor(nn.Module):
    """The mean action of a trained recurrent actor, without TensorDict or TorchRL."""

    def __init__(self, actor):
        super().__init__()
        p = parts(actor)
        if p.lstm is None:
            raise ValueError("expected a recurrent tsl_rl actor (PolicyConfig.recurrent); this one is feed-forward")
        norm, lstm, linear, bound = p.norm, p.lstm.lstm, p.head[0], p.head[1]
        self.register_buffer("mean", norm.mean.float().clone())
        self.register_buffer("std", norm.std().float().clone())
        self.clip = float(norm.clip)
        self.lstm = nn.LSTM(lstm.input_size, lstm.hidden_size, lstm.num_layers, batch_first=True)
        self.lstm.load_state_dict(lstm.state_dict())
        self.linear = nn.Linear(linear.in_features, linear.out_features)
        self.linear.load_state_dict(linear.state_dict())
        self.register_buffer("low", bound.low.clone())
        self.register_buffer("span", bound.span.clone())
        self.num_layers, self.hidden_size = lstm.num_layers, lstm.hidden_size

    def forward(self, obs: torch.Tensor, h: torch.Tensor, c: torch.Tensor):
        """One HL step for a batch of worlds."""
        x = ((obs - self.mean) / self.std).clamp(-self.clip, self.clip)
        y, (h2, c2) = self.lstm(x.unsqueeze(1), (h, c))
        return self.low + self.span * torch.sigmoid(self.linear(y[:, 0])), h2, c2

    def initial_state(self, batch: int):
        """Zero recurrent state (h, c) for `batch` new episodes."""
        z = torch.zeros(self.num_layers, batch, self.hidden_size)
        return z, z.clone()


METADATA_FILE = "tsl_rl_metadata.json"  # the TorchScript extra file; ONNX: metadata_props["tsl_rl"]


def export(actor, out_stem, obs_dim: int, onnx: bool = True, metadata: dict | None = None) -> dict:
    """Write <out_stem>.ts (TorchScript) and, if onnx, <out_stem>.onnx; returns the paths.

    metadata (JSON-serializable: robot, observation and action names, action bounds, HL rate,
    source checkpoint ...) goes into both files, so a deployment loop can check what it loaded:
    the TorchScript extra file METADATA_FILE (`torch.jit.load(path, _extra_files=...)`) and ONNX
    metadata_props["tsl_rl"] (`onnxruntime.InferenceSession(path).get_modelmeta().custom_metadata_map`),
    plus the recurrent-state shape, which the exported module fixes."""
    import json  # noqa: PLC0415

    out_stem = Path(out_stem)
    out_stem.parent.mkdir(parents=True, exist_ok=True)
    dep = DeployedActor(actor).eval()
    meta = {**(metadata or {}), "obs_dim": obs_dim, "act_dim": int(dep.low.numel()),
            "lstm_layers": dep.num_layers, "lstm_hidden": dep.hidden_size,
            "inputs": ["obs", "h", "c"], "outputs": ["action", "h_next", "c_next"]}
    text = json.dumps(meta, sort_keys=True)
    h, c = dep.initial_state(1)
    example = (torch.zeros(1, obs_dim), h, c)
    paths = {"torchscript": out_stem.with_suffix(".ts")}
    torch.jit.trace(dep, example).save(str(paths["torchscript"]), _extra_files={METADATA_FILE: text})
    if onnx:
        import onnx as onnx_lib  # noqa: PLC0415  (optional: the export extra)

        paths["onnx"] = out_stem.with_suffix(".onnx")
        torch.onnx.export(dep, example, str(paths["onnx"]), input_names=["obs", "h", "c"],
                          output_names=["action", "h_next", "c_next"], dynamo=False,
                          dynamic_axes={"obs": {0: "batch"}, "h": {1: "batch"}, "c": {1: "batch"},
                                        "action": {0: "batch"}, "h_next": {1: "batch"}, "c_next": {1: "batch"}})
        model = onnx_lib.load(str(paths["onnx"]))
        onnx_lib.helper.set_model_props(model, {"tsl_rl": text})
        onnx_lib.save(model, str(paths["onnx"]))
    return paths


def read_metadata(path) -> dict:
    """The metadata export() wrote into a .ts or .onnx file."""
    import json  # noqa: PLC0415

    path = Path(path)
    if path.suffix == ".onnx":
        import onnx as onnx_lib  # noqa: PLC0415

        props = {p.key: p.value for p in onnx_lib.load(str(path)).metadata_props}
        if "tsl_rl" not in props:
            raise ValueError(f"{path} carries no tsl_rl metadata (exported before it was added?)")
        return json.loads(props["tsl_rl"])
    extra = {METADATA_FILE: ""}
    torch.jit.load(str(path), _extra_files=extra)
    if not extra[METADATA_FILE]:
        raise ValueError(f"{path} carries no {METADATA_FILE} (exported before it was added?)")
    return json.loads(extra[METADATA_FILE])
