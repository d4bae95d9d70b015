"""Messages that name the right thing (issue 16, item 5): statuses by name, the argument a caller gave."""

from __future__ import annotations

import json

import numpy as np
import pytest

from parallel_robots._status import StatusEnum
from parallel_robots.architectures.base import ArchStatus
from parallel_robots.cli import main
from parallel_robots.control.trajectories import point_to_point, time_scaling
from parallel_robots.dynamics.simulate import SimulationStatus
from parallel_robots.exceptions import InvalidInputError
from parallel_robots.kinematics.assembly import AssemblyStatus
from parallel_robots.kinematics.forward import SolveStatus


def print_text(x) -> str:
    import io

    buf = io.StringIO()
    print(x, end="", file=buf)
    return buf.getvalue()


def test_every_status_prints_as_its_name_and_stays_an_integer():
    classes = (SimulationStatus, SolveStatus, AssemblyStatus, ArchStatus)
    assert set(classes) <= set(StatusEnum.__subclasses__())
    for cls in classes:
        for s in cls:
            assert str(s) == s.name and f"{s}" == s.name and print_text(s) == s.name and f"{s:>12}" == f"{s.name:>12}"
            assert f"{s:d}" == str(int(s)) and s == int(s) and cls(int(s)) is s  # the kernels' integers
            assert json.loads(json.dumps({"status": s})) == {"status": int(s)}


def test_a_bad_profile_names_the_argument_the_caller_gave():
    p, R = np.array([0.0, 0.0, 1.0]), np.eye(3)
    with pytest.raises(InvalidInputError, match=r"^profile must be one of 'cubic', 'quintic'.*; got 'foo'$"):
        point_to_point(p, R, p + 0.01, R, 1.0, profile="foo")
    with pytest.raises(InvalidInputError, match=r"takes no parameter 'v_max' in profile_params \(allowed: none\)"):
        point_to_point(p, R, p + 0.01, R, 1.0, profile="quintic", profile_params={"v_max": 1.0})
    with pytest.raises(InvalidInputError, match=r"^profile_params must be a dict"):
        point_to_point(p, R, p + 0.01, R, 1.0, profile_params=[1.0])
    with pytest.raises(InvalidInputError, match=r"^kind must be one of"):  # time_scaling's argument is `kind`
        time_scaling("foo", [0.0], 1.0)


@pytest.mark.parametrize("argv", [["export", "mjcf"], ["report", "--no-simulation"]])
def test_an_output_file_given_as_a_folder_does_not_advise_overwrite(tmp_path, capsys, argv):
    (tmp_path / "adir").mkdir()
    for extra in ([], ["--overwrite"]):  # the advice must not be one that then fails
        assert main([*argv, "-o", str(tmp_path / "adir"), *extra]) == 2
        err = capsys.readouterr().err
        assert "is a folder; give a file name" in err and "--overwrite" not in err
