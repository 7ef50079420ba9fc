"""Surrogate files: round trip, identity hash, refusal for other parameters, cache retraining."""

import json

import numpy as np
import pytest
from ersfd import ERSFDParams, Grid
from ersfd.surrogate import SurrogateMismatch, TrainSpec, for_params, identity_hash, load
from ersfd.surrogate_check import random_states


def test_round_trip_gives_identical_numbers(sur_pi, tmp_path):
    path = sur_pi.save(tmp_path / "s.npz")
    back = load(path, params=sur_pi.params, film="pi")
    X = random_states(40, sur_pi.params.c1, sur_pi.eps_max, seed=1)
    assert np.array_equal(back.forces_many(X), sur_pi.forces_many(X))
    assert np.array_equal(back.packed(), sur_pi.packed())
    assert back.hash == sur_pi.hash == identity_hash(sur_pi.params, "pi", sur_pi.grid)
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        assert int(z["n_centres"]) == sur_pi.n_centres and str(z["hash"]) == sur_pi.hash
        assert z["training_error"][0] == pytest.approx(sur_pi.stats["val_max_rel_error"])
    assert set(meta["params"]) == set(ERSFDParams.__dataclass_fields__)
    assert meta["film"] == "pi" and meta["grid"] == [sur_pi.grid.n_theta, sur_pi.grid.n_z]


def test_load_refuses_other_parameters_naming_them(sur_pi, tmp_path):
    path = sur_pi.save(tmp_path / "s.npz")
    other = sur_pi.params.replace(h_boss=0.15e-3, mu=0.02)
    with pytest.raises(SurrogateMismatch) as exc:
        load(path, params=other)
    msg = str(exc.value)
    assert "h_boss" in msg and "mu" in msg and "c1" in msg and "L:" not in msg
    with pytest.raises(SurrogateMismatch, match="film"):
        load(path, film="2pi")
    with pytest.raises(SurrogateMismatch, match="grid"):
        load(path, grid=Grid(16, 8))


def test_load_refuses_a_tampered_file(sur_pi, tmp_path):
    path = sur_pi.save(tmp_path / "s.npz")
    with np.load(path) as z:
        data = dict(z)
    meta = json.loads(str(data["meta"]))
    meta["params"]["L"] = 0.03  # parameters changed, hash kept
    data["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "t.npz", **data)
    with pytest.raises(SurrogateMismatch, match="hash"):
        load(tmp_path / "t.npz")


def test_for_params_retrains_into_the_cache_once(tmp_path, monkeypatch):
    import ersfd.surrogate as S

    params = ERSFDParams(h_boss=0.22e-3)
    with pytest.raises(SurrogateMismatch, match="h_boss"):
        for_params(params, cache_dir=tmp_path)
    tiny = TrainSpec(n_eps=5, n_b=4, n_phi=8, n_val_pos=4, n_val_dir=4)
    sur = for_params(params, cache_dir=tmp_path, retrain=True, spec=tiny)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    monkeypatch.setattr(S, "train", lambda *a, **k: pytest.fail("retrained although cached"))
    again = for_params(params, cache_dir=tmp_path, retrain=True)
    assert again.hash == sur.hash
