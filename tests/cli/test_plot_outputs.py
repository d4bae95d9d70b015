"""What the plot files of ``workspace`` show (issue 16): the maps are cut where the workspace slice is."""

from __future__ import annotations

import numpy as np

from parallel_robots.cli import main
from parallel_robots.report.slices import slice_layers


def test_workspace_maps_are_cut_at_the_height_of_the_workspace_slice(tmp_path, capsys):
    out = tmp_path / "ws"
    assert main(["workspace", "--resolution", "10", "--maps", "-o", str(out)]) == 0
    capsys.readouterr()
    with np.load(out / "workspace.npz") as z, np.load(out / "maps.npz") as m:
        from types import SimpleNamespace

        kz, _ = slice_layers(SimpleNamespace(feasible=z["feasible"]))
        assert float(m["offset"]) == float(z["z"][kz])  # workspace.png's x-y slice (its title says z = …)
        assert str(m["plane"]) == "xy"
