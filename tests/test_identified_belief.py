"""The identified model as the controller's belief: ``run_scenario(belief=...)``, ``youbot simulate
--params identified.yaml``, and the identify-then-control comparison on MuJoCo.

The comparison runs at a modest size by default (10 s recordings, 8 s runs); set
``YOUBOT_BELIEF_FULL=1`` for the documented size (40 s recordings, 60 s runs).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import yaml

import youbot_model as ym
from control.apps.cli import main
from control.experiments import scenarios
from control.experiments.belief import split_params
from youbot_model import dynamics
from youbot_model.exceptions import DescriptionError, OptionError
from youbot_model.params import load_params

WIDTH = 2e-3  # the Coulomb width of the hand-made identification (not any default)


def _identified(path, base="kuka", section=True):
    """A parameter file as ``youbot identify`` writes it (by hand): the base set with other link
    masses and joint friction, and an ``identification:`` section."""
    data = load_params(base)
    for i in range(1, 6):
        data["links"][f"arm_link_{i}"]["mass"] *= 1.0 + 0.1 * i
        j = data["joints"][f"arm_joint_{i}"]
        j["damping"], j["friction"] = 0.3 * i, 0.1 * i
    if section:
        data["identification"] = {"source": "train.npz", "base_params": base,
                                  "settings": {"cutoff": 10.0, "coulomb_width": WIDTH}}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def ident(tmp_path_factory):
    return _identified(tmp_path_factory.mktemp("belief") / "identified.yaml")


def test_split_params_tells_an_identified_file_from_a_parameter_set(tmp_path, ident):
    assert split_params(ident) == ("kuka", str(ident))
    thesis = _identified(tmp_path / "on_thesis.yaml", base="thesis")
    assert split_params(thesis) == ("thesis", str(thesis))
    plain = _identified(tmp_path / "plain.yaml", section=False)
    assert split_params(plain) == (str(plain), None)
    assert split_params("kuka") == ("kuka", None) and split_params("thesis") == ("thesis", None)
    data = yaml.safe_load(ident.read_text())
    data["identification"]["base_params"] = 3
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(DescriptionError, match="base_params"):
        split_params(tmp_path / "bad.yaml")


def _capture(monkeypatch):
    """Record the controller and the plant run_scenario builds."""
    import control.experiments.controllers as controllers
    import control.sim.plants as plants

    seen = {}
    make_controller, make_plant = controllers.make_controller, plants.make_plant

    def controller(*a, **k):
        seen["controller"] = make_controller(*a, **k)
        return seen["controller"]

    def plant(*a, **k):
        seen["plant"] = make_plant(*a, **k)
        return seen["plant"]

    monkeypatch.setattr(scenarios, "make_controller", controller)
    monkeypatch.setattr(controllers, "make_controller", controller)
    monkeypatch.setattr(plants, "make_plant", plant)
    return seen


def test_run_scenario_with_a_belief_builds_the_controller_on_it(monkeypatch, ident):
    seen = _capture(monkeypatch)
    res = scenarios.run_scenario("frantic", belief=ident, duration=0.05)
    ctrl, plant = seen["controller"], seen["plant"]
    believed = ym.load("fixed", params=ident).model
    kuka = ym.load("fixed").model
    n = kuka.nv
    # the controller: the identified model, unperturbed, its friction, the file's Coulomb width
    assert ctrl.options.friction_init == "identified" and ctrl.options.coulomb_width == WIDTH
    w0, pi = ctrl.initial_weights, dynamics.parameter_vector(believed)
    np.testing.assert_array_equal(w0[: pi.size], pi)
    np.testing.assert_array_equal(w0[-2 * n :], np.concatenate([believed.damping, believed.friction]))
    assert not np.allclose(pi, dynamics.parameter_vector(kuka))  # the file's numbers, not the truth's
    # the plant: the truth, the base parameter set
    truth = dynamics.parameter_vector(plant.true_model)
    np.testing.assert_array_equal(truth, dynamics.parameter_vector(kuka))
    np.testing.assert_array_equal(plant.true_model.damping, kuka.damping)
    m = res.metrics
    assert m["belief"] == str(ident) and m["perturb"] == 0.0 and m["params"] == "kuka" and m["stable"]
    # a pinocchio.Model as the belief: the controller's default Coulomb width
    res = scenarios.run_scenario("frantic", belief=believed, duration=0.05)
    assert res.metrics["belief"] == "<pinocchio.Model>"
    assert seen["controller"].options.friction_init == "identified"
    np.testing.assert_array_equal(seen["controller"].initial_weights[: pi.size], pi)
    # no belief: today's meaning (perturbed, friction from zero)
    res = scenarios.run_scenario("frantic", duration=0.05)
    assert "belief" not in res.metrics and res.metrics["perturb"] == 0.5
    assert seen["controller"].options.friction_init == "zero"


def test_contradictions_with_a_belief_are_refused(ident):
    for kwargs in ({"perturb": 0.5}, {"robot": "ur5"}, {"tool": "arm_link_5"}):
        with pytest.raises(OptionError):
            scenarios.run_scenario("frantic", belief=ident, duration=0.05, **kwargs)
    for name in ("kinematic-circle", "teach", "yield"):
        with pytest.raises(OptionError, match=name):
            scenarios.run_scenario(name, belief=ident)
    with pytest.raises(OptionError, match="belief"):
        scenarios.run_scenario("frantic", belief=42, duration=0.05)


def test_simulate_params_identified_is_the_belief(tmp_path, capsys, ident):
    out = tmp_path / "run"
    assert main(["simulate", "frantic", "--params", str(ident), "--duration", "0.05", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["belief"] == str(ident) and result["params"] == "kuka" and result["perturb"] == 0.0
    # a plain file keeps today's meaning: the plant's parameters, perturbed belief
    plain = _identified(tmp_path / "plain.yaml", section=False)
    assert main(["simulate", "frantic", "--params", str(plain), "--duration", "0.05", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert "belief" not in result and result["params"] == str(plain) and result["perturb"] == 0.5
    capsys.readouterr()
    for extra in (["--perturb", "0.5"], ["--tool", "arm_link_5"]):
        assert main(["simulate", "frantic", "--params", str(ident), "--duration", "0.05", *extra]) == 2
        err = capsys.readouterr().err
        assert err.strip().count("\n") == 0 and "Traceback" not in err and err.strip(), err
    assert main(["simulate", "kinematic-circle", "--params", str(ident)]) == 2


FULL = os.environ.get("YOUBOT_BELIEF_FULL") == "1"


def test_identified_belief_tracks_at_least_twice_better_at_the_start(tmp_path):
    """Acceptance: MuJoCo recordings -> identify -> frantic on MuJoCo; the first-5-s tracking
    error (RMS of ‖e‖) with the identified belief is >= 2x lower than with the nominal model
    off by ±50 % (inertia and friction); both runs stable, every torque finite and within the
    effort limits."""
    from control.experiments.identified_belief import compare_beliefs, comparison_table

    # modest: one friction model (the one the full-size selection picks) instead of the selection
    size = (dict(recording_duration=40.0, duration=60.0) if FULL
            else dict(recording_duration=10.0, duration=8.0, late=3.0, default_run=False,
                      identify_options={"friction": "coulomb+stick"}))  # fmt: skip
    report = compare_beliefs(tmp_path, **size)
    print(comparison_table(report))
    for key in ("identified", "perturbed"):
        r = report[key]
        assert r["stable"] and r["torques_finite"] and r["torques_within_limits"], (key, r)
    assert report["identified"]["belief"] == str(tmp_path / "identified.yaml")
    assert report["ratios"]["early_rms_rad"] >= 2.0, report["ratios"]
    assert report["perturbed"]["early_rms_rad"] >= 2.0 * report["identified"]["early_rms_rad"]
