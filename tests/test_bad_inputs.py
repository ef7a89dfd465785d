"""Bad or hostile inputs a new user gives: each is one line `spotter: error: ...` with exit code 2, before any work
and with nothing written (output paths are checked up front, run folders on load), or runs with a one-line
warning where the value is a documented clamp. One test per class of input, over its concrete inputs."""

import shutil
from pathlib import Path

import pytest

from spotter.cli import main

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "robots"
PAST_64_BITS = str(2**64)


def run_cli(argv: list, capsys) -> tuple[int, str]:
    """The command's exit code (argparse's SystemExit included) and its stderr."""
    capsys.readouterr()
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def files_under(*roots: Path) -> dict[str, tuple[int, int]]:
    """Every path under the roots with its size and modification time: a folder's changes when an entry comes or
    goes, so even a temporary file that was removed again shows."""
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns) for root in roots for p in [root, *root.rglob("*")]}


def assert_refused(argv: list, capsys, *roots: Path, says: str = "") -> str:
    """The command fails with exit code 2 and one `spotter: error:` line (containing `says`), writing nothing under
    the roots."""
    before = files_under(*roots)
    code, err = run_cli(argv, capsys)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("spotter: error: "), err
    assert "Traceback" not in err and says in lines[0], err
    assert files_under(*roots) == before, "something was written"
    return lines[0]


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory) -> Path:
    """A 2-iteration kxr walk run folder without periodic evaluations (seconds to train); tests copy it to break it."""
    runs = tmp_path_factory.mktemp("runs")
    argv = ["train", "walk/kxr", "--iterations", "2", "--num-envs", "4", "--set", "eval.every=0"]
    assert main(argv + ["--runs", str(runs), "--name", "run"]) == 0
    return runs / "run"


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "a_file"
    path.write_text("not a folder\n")
    return path


# ----- output paths that cannot be written: checked before any work -----

OUTPUTS = {
    "train --runs is a file": lambda run, f: ["train", "walk/kxr", "--iterations", "1", "--num-envs", "4", "--runs", f],
    "train --runs under a file": lambda run, f: ["train", "--iterations", "1", "--num-envs", "4", "--runs", f / "runs"],
    "eval --out under a file": lambda run, f: ["eval", run, "--episodes", "1", "--out", f / "eval.json"],
    "eval --out is a folder": lambda run, f: ["eval", run, "--episodes", "1", "--out", f.parent],
    "export --out under a file": lambda run, f: ["export", run, "--out", f / "policy.onnx"],
    "play --video under a file": lambda run, f: ["play", run, "--video", f / "walk.mp4"],
    "baseline --video under a file": lambda run, f: ["baseline", "walk", "--robot", "kxr", "--video", f / "w.mp4"],
    "baseline --log under a file": lambda run, f: ["baseline", "walk", "--robot", "kxr", "--log", f / "log.csv"],
    "robots check --write-config": lambda run, f: ["robots", "check", "kxr", "--write-config", f / "kxr.json"],
    "robots render --out": lambda run, f: ["robots", "render", "kxr", "--out", f / "kxr.png"],
    "robots xml --out": lambda run, f: ["robots", "xml", "kxr", "--out", f / "kxr.xml"],
    "experiment --out": lambda run, f: ["experiment", "torque", "--robot", "kxr", "--policy", run, "--out", f],
    "report --out": lambda run, f: ["report", "--out", f],
}


@pytest.mark.parametrize("case", OUTPUTS)
def test_unwritable_output_paths_are_refused_up_front(case, trained_run, a_file, tmp_path, capsys):
    line = assert_refused(OUTPUTS[case](trained_run, a_file), capsys, tmp_path, trained_run)
    assert "not a folder" in line or "not a file" in line


def test_missing_folders_of_an_output_path_are_made(trained_run, tmp_path, capsys):
    """Not an error: a missing folder is made when the file is written, by every output (export's too)."""
    out = tmp_path / "new" / "folders" / "policy.onnx"
    code, err = run_cli(["export", trained_run, "--out", out], capsys)
    assert code == 0 and out.is_file(), err


# ----- run folders: config, robot and checkpoint checked on load -----


def _garbage_config(run: Path) -> None:
    (run / "config.toml").write_text("this is [not toml\n")


def _missing_robot(run: Path) -> None:
    text = (run / "config.toml").read_text()
    (run / "config.toml").write_text(text.replace('name = "kxr"', 'name = "nobody"', 1))


def _truncated_checkpoint(run: Path) -> None:
    latest = run / "checkpoints" / "latest.pt"
    latest.write_bytes(latest.read_bytes()[: latest.stat().st_size // 2])


BREAKAGES = {
    "garbage config.toml": (_garbage_config, "not TOML"),
    "config.toml names a missing robot": (_missing_robot, "unknown robot 'nobody'"),
    "truncated latest.pt": (_truncated_checkpoint, "cannot read checkpoint"),
}
LOADERS = {
    "eval": lambda run: ["eval", run, "--episodes", "1"],
    "play": lambda run: ["play", run],
    "export": lambda run: ["export", run],
    "resume": lambda run: ["train", "--resume", run, "--iterations", "5"],
    "experiment": lambda run: ["experiment", "torque", "--robot", "kxr", "--policy", run, "--out", run.parent / "x"],
}


@pytest.mark.parametrize("loader", LOADERS)
@pytest.mark.parametrize("breakage", BREAKAGES)
def test_broken_run_folders_are_refused_on_load(breakage, loader, trained_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(trained_run, run)
    damage, says = BREAKAGES[breakage]
    damage(run)
    line = assert_refused(LOADERS[loader](run), capsys, tmp_path, says=says)
    assert str(run) in line


RUN_MISUSES = {
    "eval --best without evaluations": (["eval", "RUN", "--best"], "no periodic evaluations"),
    "experiment torque --robot jaxon, a kxr policy": (
        ["experiment", "torque", "--robot", "jaxon", "--policy", "RUN", "--out", "TMP"],
        "trained on kxr, not on --robot jaxon",
    ),
    "resume below what is done": (["train", "--resume", "RUN", "--iterations", "1"], "already reached"),
    "resume at what is done": (["train", "--resume", "RUN", "--iterations", "2"], "already reached"),
    "resume a finished run without a budget": (["train", "--resume", "RUN"], "its budget of 2 iterations"),
}


@pytest.mark.parametrize("case", RUN_MISUSES)
def test_a_run_folder_used_for_what_it_cannot_give_is_refused(case, trained_run, tmp_path, capsys):
    argv, says = RUN_MISUSES[case]
    argv = [trained_run if a == "RUN" else tmp_path if a == "TMP" else a for a in argv]
    assert_refused(argv, capsys, tmp_path, trained_run, says=says)


# ----- numbers out of range: the argument types, or the command's range checks before it runs -----

OUT_OF_RANGE = {
    "train --seed past 64 bits": ["train", "--seed", PAST_64_BITS],
    "train --seed negative": ["train", "--seed", "-1"],
    "train --set seed past 32 bits": ["train", "--set", f"seed={2**32}", "--iterations", "1"],
    "eval --seed past 64 bits": ["eval", "RUN", "--seed", PAST_64_BITS],
    "play --seed past 64 bits": ["play", "RUN", "--seed", PAST_64_BITS],
    "baseline --seed past 64 bits": ["baseline", "walk", "--seed", PAST_64_BITS],
    "experiment --seed past 64 bits": ["experiment", "push", "--seed", PAST_64_BITS],
    "train --num-envs past a C int": ["train", "--num-envs", str(10**11)],
    "bench --seconds 0": ["bench", "--seconds", "0"],
    "bench --threads -1": ["bench", "--threads", "-1"],
    "baseline --speed nan": ["baseline", "walk", "--robot", "kxr", "--speed", "nan"],
    "baseline --lateral inf": ["baseline", "walk", "--robot", "kxr", "--lateral", "inf"],
    "baseline --turn 1e9": ["baseline", "walk", "--robot", "kxr", "--turn", "1e9"],
    "baseline --sensor-noise -1": ["baseline", "walk", "--robot", "kxr", "--sensor-noise", "-1"],
    "baseline push after the end": ["baseline", "walk", "--robot", "kxr", "--duration", "1", "--push", "50@30"],
    "eval --command 1e9,0,0": ["eval", "RUN", "--command", "1e9,0,0"],
    "eval --command 0,5,0": ["eval", "RUN", "--command", "0,5,0"],
    "play --command 1e9,0,0": ["play", "RUN", "--command", "1e9,0,0"],
}


@pytest.mark.parametrize("case", OUT_OF_RANGE)
def test_numbers_out_of_range_are_refused(case, trained_run, tmp_path, capsys):
    argv = [trained_run if a == "RUN" else a for a in OUT_OF_RANGE[case]]
    assert_refused(argv + (["--runs", tmp_path] if argv[0] == "train" else []), capsys, tmp_path, trained_run)


def test_a_command_just_outside_the_trained_range_runs_with_a_warning(trained_run, tmp_path, capsys):
    """A walk's 0 m/s (to see it stand) is below kxr's trained forward range: it runs, and says so on one line."""
    out = tmp_path / "eval.json"
    argv = ["eval", trained_run, "--command", "0,0,0", "--episodes", "1", "--duration", "0.2", "--out", out]
    code, err = run_cli(argv, capsys)
    assert code == 0 and out.is_file()
    (line,) = err.strip().splitlines()
    assert line.startswith("spotter: warning: --command: vx 0 is outside the range") and "trained on" in line


# ----- run names that would land outside --runs -----


@pytest.mark.parametrize("name", ["../escaped", "/tmp/absolute", "a/b", "..", ".", ""])
def test_run_names_must_stay_inside_runs(name, tmp_path, capsys):
    argv = ["train", "--iterations", "1", "--num-envs", "4", "--runs", tmp_path / "runs", "--name", name]
    assert_refused(argv, capsys, tmp_path, says="one folder name inside --runs")


# ----- settings that cannot run on this machine or with this backend -----

SETTINGS = {
    "ppo.num_mini_batches past the batch": (["--num-envs", "4", "--set", "ppo.num_mini_batches=1000"], "at most the"),
    "--device cuda on the mujoco backend": (["--device", "cuda"], "mujoco backend simulates on the CPU"),
    "--num-envs that cannot be allocated": (["--num-envs", str(10**9)], "GiB of memory"),
    "a reward term's param it does not take": (
        ["--set", "skill.rewards.foot_slip.params.scale=2"],
        "reward term 'foot_slip' takes no param 'scale'",
    ),
}


@pytest.mark.parametrize("case", SETTINGS)
def test_training_settings_that_cannot_run_are_refused(case, tmp_path, capsys):
    flags, says = SETTINGS[case]
    argv = ["train", "walk/kxr", "--iterations", "1", "--runs", tmp_path / "runs", *flags]
    assert_refused(argv, capsys, tmp_path, says=says)


def test_bench_refuses_cuda_on_the_mujoco_backend(tmp_path, capsys):
    assert_refused(["bench", "--robots", "kxr", "--device", "cuda"], capsys, tmp_path, says="--backend warp")


# ----- robot files -----


@pytest.mark.parametrize("command", ["show", "train"])
def test_a_urdf_whose_collision_mesh_is_missing_is_refused(command, tmp_path, capsys):
    package = tmp_path / "tiny_description"
    shutil.copytree(FIXTURES / "ros" / "tiny_description", package)
    (package / "meshes" / "shin.obj").unlink()
    urdf = package / "urdf" / "tiny.urdf"
    argv = ["robots", "show", urdf] if command == "show" else ["train", "--robot", urdf, "--runs", tmp_path / "runs"]
    assert_refused(argv, capsys, tmp_path, says="package://tiny_description/meshes/shin.obj")
