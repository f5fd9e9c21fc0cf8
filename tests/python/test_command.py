"""The `iil-teach` command that `pip install ./crates/iil-py` puts beside the interpreter
(scripts/test.sh installs iil so): the Rust binary of crates/iil-teach, knowing the shipped
configs by name outside the repository. `maturin develop` installs no command."""

import pathlib
import subprocess
import sysconfig

import iil.teach

COMMAND = pathlib.Path(sysconfig.get_path("scripts")) / "iil-teach"


def iil_teach(*args: str, cwd: pathlib.Path) -> str:
    """Runs the installed command with `args` in `cwd`; its stdout."""
    assert COMMAND.is_file(), (f"{COMMAND} is missing: install iil with `pip install "
                               "./crates/iil-py` (maturin develop installs no command)")
    done = subprocess.run([str(COMMAND), *args], cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_command_runs_a_shipped_config_as_python_does(tmp_path, monkeypatch):
    assert "Usage: iil-teach" in iil_teach("--help", cwd=tmp_path)
    listed = [line.split()[0] for line in iil_teach("configs", cwd=tmp_path).splitlines()]
    assert listed == iil.teach.configs()
    short = ["--episodes", "1", "--eval-episodes", "1", "--test-episodes", "1", "--name", "x"]
    (tmp_path / "cli").mkdir()
    iil_teach("run", "--config", "cartpole_dcoach", *short, cwd=tmp_path / "cli")
    (tmp_path / "py").mkdir()
    monkeypatch.chdir(tmp_path / "py")
    summary = iil.teach.run("cartpole_dcoach", name="x", episodes=1, eval_episodes=1,
                            test_episodes=1)
    assert (tmp_path / "cli" / "runs" / "x.mcap").read_bytes() == summary.log_path.read_bytes()
