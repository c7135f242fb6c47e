"""The second campaign's tracebacks, silently accepted inputs and wrong messages, one test each: every
one is now exit 2 with a message naming the field and what is allowed, before any work (the allowed
ranges are typed from their stated reasons: numpy's seed range, RULES' +-1e7 for Eq. 11's coefficients,
20 engine steps a swing as for a stance)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from leglab.__main__ import main as leglab_main
from leglab.errors import ConfigError
from leglab.model.params import load_params
from tests import REPO
from validate.__main__ import main as validate_main
from validate.design import cli as vdesign
from validate.executors import Interrupted
from validate.studies.drake import main as drake_main

TINY = ["--sobol-log2", "7", "--de-popsize", "5", "--de-maxiter", "2", "--local-maxfev", "5"]


def _err(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def _exit(func, argv: list[str]) -> int:
    try:
        return func(argv)
    except SystemExit as exc:  # argparse's usage errors
        return exc.code


@pytest.mark.parametrize("option", ["--out", "--config"])
@pytest.mark.parametrize("command", [["plan"], ["design"], ["sweep"], []])
def test_over_long_paths_are_refused(command, option, tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    main = leglab_main if command in (["plan"], ["design"]) else validate_main
    for path, says in (("n" * 256, "at most 255 bytes a name"), ("/".join(["p" * 250] * 17), "under 4096 bytes")):
        assert main([*command, option, path]) == 2
        err = _err(capsys)
        assert option in err and says in err
    assert list(tmp_path.iterdir()) == []


def test_a_toml_nested_5000_deep_is_refused(tmp_path, capsys) -> None:
    cfg = tmp_path / "deep.toml"
    cfg.write_text("[leg]\nm = " + "[" * 5000 + "]" * 5000 + "\n")
    assert leglab_main(["plan", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert f"config file '{cfg}' nests its tables or arrays too deeply" in _err(capsys)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("seed", ["-1", str(2**64)])
@pytest.mark.parametrize("command", ["leglab", "validate"])
def test_seeds_outside_numpys_range_are_refused(command, seed, tmp_path, capsys) -> None:
    main = leglab_main if command == "leglab" else validate_main
    assert _exit(main, ["design", "--seed", seed, "--out", str(tmp_path / "o")]) == 2
    assert "argument --seed" in (err := _err(capsys)) and "allowed: an integer 0 .. 4294967295" in err
    assert not (tmp_path / "o").exists()


def test_the_drake_study_is_guarded(capsys) -> None:
    assert drake_main(["--quick", "--set", "leg.m=nan"]) == 2
    assert "leg.m = nan: not finite" in _err(capsys)


def test_a_bad_mujoco_gl_is_named_and_runs_do_not_break(tmp_path) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO), "MUJOCO_GL": "bogus"}
    run = subprocess.run([sys.executable, "-m", "validate", "stride", "--strides", "0"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "--strides = 0" in run.stderr  # mujoco imported; the input is judged
    assert "MUJOCO_GL='bogus' is not a MuJoCo rendering backend (allowed: egl, osmesa, glfw)" in run.stderr


# --- accepted or dropped in silence ---------------------------------------------------------------
@pytest.mark.parametrize("args, says", [
    (["--strides", "1000000000"], "--strides = 1000000000: out of range; allowed: an integer 1 .. 1000"),
    (["--swing", "1e-9"], "--swing = 1e-09: out of range; allowed: 20 x the engines' step (0.00025 s) = 0.005 s"),
    (["--swing", "0.2", "--search"], "--search with --swing"),
    (["--set", "sim.ground=contact"], "sim.ground is given but python -m validate stride runs every route on "
                                      "frictional ground"),
])
def test_stride_inputs_it_would_not_honour_are_refused(args, says, tmp_path, capsys) -> None:
    assert validate_main(["stride", *args, "--out", str(tmp_path / "s")]) == 2
    assert says in _err(capsys)
    assert not (tmp_path / "s").exists()


def test_settings_a_command_does_not_use_are_refused(tmp_path, capsys) -> None:
    assert leglab_main(["design", "--set", "sim.kp=5000", "--out", str(tmp_path / "d")]) == 2
    assert "sim.kp is given but python -m leglab design checks the plan alone" in _err(capsys)
    assert drake_main(["--quick", "--set", "drake.approximation=sap"]) == 2
    assert "drake.approximation is given but the study runs each contact approximation in turn" in _err(capsys)
    assert not (tmp_path / "d").exists()


def test_eq11_coefficient_bounds_obey_rules(tmp_path, capsys) -> None:
    assert leglab_main(["design", "--space", "plan.phi2_coeffs_deg[0]=1e30:1e31", "--out", str(tmp_path / "d")]) == 2
    assert "bound 1e+30 rejected: plan.phi2_coeffs_deg[0] = 1e+30: out of range; allowed: -1e+07 <= each <= 1e+07" in \
        _err(capsys)


def test_validate_design_workers(tmp_path, capsys) -> None:
    assert validate_main(["design", "--workers", "-1", "--out", str(tmp_path / "d")]) == 2
    assert "--workers -1: allowed: an integer >= 0" in _err(capsys)
    cpus = os.cpu_count() or 1
    # A huge count is capped and said; the bad --space after it ends the run before any work.
    assert validate_main(["design", "--workers", "1000", "--space", "plan.nope=1:2", "--out", str(tmp_path / "d")]) == 2
    err = _err(capsys)
    assert f"--workers 1000 capped at {cpus} ({cpus} CPU(s))" in err and "unknown key 'plan.nope'" in err
    assert not (tmp_path / "d").exists()


# --- messages ---------------------------------------------------------------------------------------
def test_an_interrupted_validate_design_does_not_claim_kept_jobs(monkeypatch) -> None:
    def interrupted(*args, **kwargs):
        raise Interrupted(26, 0, 3)

    monkeypatch.setattr(vdesign, "run_jobs", interrupted)
    runner = vdesign.executor_runner(0, None, {})
    with pytest.raises(Interrupted) as info:
        runner(len, [[1], [2]])
    assert str(info.value).startswith("interrupted: nothing was written") and "kept" not in str(info.value)


def _summary_doc() -> dict:
    return {"feasible_fraction": 0.5, "n_evaluated": 10, "feasible_fraction_sobol": 0.4, "n_feasible": 5,
            "verification": {"n_verified": 0, "n_feasible_physics": 0}, "best": {"sets": None},
            "binding_counts_infeasible": {}}


@pytest.mark.parametrize("table3", [True, False])
def test_the_final_line_lists_only_what_was_written(table3, capsys) -> None:
    vdesign.print_summary(_summary_doc(), Path("D"), table3)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("wrote D/ (design.json, region.csv, design.md")
    assert ("table3_consistent.md" in last) == table3


def test_a_10_mb_value_is_echoed_cut(capsys) -> None:
    value = "x" * 10_000_000
    for sets in ([f"leg.m={value}"], [f"plan.{value}=1"], [f"{value}.m=1"], [f"spring.law={value}"]):
        with pytest.raises(ConfigError) as info:
            load_params(sets=sets)
        assert len(str(info.value)) < 600 and "... (" in str(info.value)
    assert validate_main(["sweep", "--grid", f"plan.phi10_deg={value}"]) == 2
    assert len(_err(capsys)) < 600


@pytest.mark.parametrize("item, near", [("plan.phi10=30", "plan.phi10_deg"), ("plan.formulaton=printed",
                                                                            "plan.formulation"),
                                        ("spring.law=torsinal", "torsional"), ("sim.kpp=1", "sim.kp")])
def test_an_unknown_name_gets_the_nearest_allowed_one(item, near, tmp_path) -> None:
    with pytest.raises(ConfigError, match=f"did you mean {near}\\?"):
        load_params(sets=[item])
    key, value = item.split("=")
    sec, name = key.split(".")
    cfg = tmp_path / "p.toml"
    cfg.write_text(f"[{sec}]\n{name} = {value if value[0].isdigit() else repr(value)}\n".replace("'", '"'))
    with pytest.raises(ConfigError, match=f"did you mean {near}\\?"):
        load_params(cfg)


def test_grid_and_space_suggest_too(capsys) -> None:
    assert validate_main(["sweep", "--grid", "plan.phi10=30,31"]) == 2
    assert "did you mean plan.phi10_deg?" in _err(capsys)
    assert leglab_main(["design", "--space", "plan.phi10=20:30"]) == 2
    assert "did you mean plan.phi10_deg?" in _err(capsys)
