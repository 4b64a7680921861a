"""The SRKW whale model: KDE placement, depth model, linear / OU motion with coastline avoidance, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from scipy.spatial import cKDTree

from mute_console.cli.main import main
from mute_console.data.environment import Environment, load_environment, point_xy
from mute_console.errors import MuteError
from mute_console.paths import SCENARIOS_DIR
from mute_console.scenario import load_scenario
from mute_console.whales import (
    SRKW_DEPTH,
    Habitat,
    LinearMotion,
    OUMotion,
    StaticMotion,
    WhaleDensity,
    WhaleStates,
    WhaleTracks,
    fixed_whales,
    habitat_for,
    motion_model,
    sample_whales,
    simulate_tracks,
    whales_for_scenario,
)
from mute_console.whales.density import clear_density_cache, fit_whale_density

TIMES_12H = np.arange(0.0, 12 * 3600.0 + 1.0, 60.0)


@pytest.fixture(scope="module")
def env() -> Environment:
    return load_environment()


@pytest.fixture(scope="module")
def density(env: Environment) -> WhaleDensity:
    """A real cross-validated fit (no file cache); later calls in this process reuse it from memory."""
    clear_density_cache()
    return fit_whale_density(env.sightings, use_file_cache=False)


@pytest.fixture(scope="module")
def habitat(env: Environment) -> Habitat:
    return habitat_for(env)


@pytest.fixture(scope="module")
def start(env: Environment, density: WhaleDensity, habitat: Habitat) -> WhaleStates:
    return sample_whales(env, 40, seed=3, density=density, habitat=habitat)


@pytest.fixture(scope="module")
def tracks_12h(start: WhaleStates, habitat: Habitat) -> dict[str, WhaleTracks]:
    """40 KDE whales over 12 h at 60 s steps, per motion model."""
    return {
        name: simulate_tracks(start, TIMES_12H, motion_model(name), habitat, seed=7)
        for name in ("linear", "ou")
    }


def _uniform_water(habitat: Habitat, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    g = habitat.grid
    cells = rng.choice(np.flatnonzero(~g.land.ravel()), 3 * n)
    iy, ix = np.unravel_index(cells, g.shape)
    h = g.spacing_m / 2
    x = g.x[ix] + rng.uniform(-h, h, cells.size)
    y = g.y[iy] + rng.uniform(-h, h, cells.size)
    ok = habitat.valid_points(x, y)
    return x[ok][:n], y[ok][:n]


# ------------------------------------------------------------------ density
def test_cv_bandwidth_is_an_interior_optimum(density: WhaleDensity) -> None:
    bw = density.bandwidths_m
    assert not density.from_cache
    assert bw[0] < density.bandwidth_m < bw[-1]
    assert np.all(np.isfinite(density.cv_scores))
    assert density.cv_score == pytest.approx(density.cv_scores.max())
    # a real optimum: both ends of the grid score clearly worse
    assert density.cv_scores[0] < density.cv_score - 0.1
    assert density.cv_scores[-1] < density.cv_score - 0.1
    assert density.summary()["n_sightings"] == density.n_points > 100


def test_kde_samples_in_water_and_near_sightings(
    env: Environment, density: WhaleDensity, habitat: Habitat
) -> None:
    rng = np.random.default_rng(5)
    x, y = density.sample_xy(400, rng, habitat.valid_points)
    assert x.size == 400
    assert habitat.valid_points(x, y).all()
    assert not env.coastline.is_land_xy(x, y).any()
    assert env.grid.is_water_xy(x, y).all()
    ux, uy = _uniform_water(habitat, 400, rng)
    tree = cKDTree(density.points_xy)
    d_kde = tree.query(np.column_stack([x, y]))[0].mean()
    d_uni = tree.query(np.column_stack([ux, uy]))[0].mean()
    assert d_kde < 0.3 * d_uni
    assert density.log_density_xy(x, y).mean() > density.log_density_xy(ux, uy).mean() + 5.0


def test_rejection_sampling_is_bounded(density: WhaleDensity) -> None:
    with pytest.raises(MuteError, match="could place only 0 of 3 whales"):
        density.sample_xy(3, np.random.default_rng(0), lambda x, y: np.zeros(np.shape(x), bool), max_rounds=4)


# -------------------------------------------------------------------- depth
def test_depth_distribution(env: Environment, density: WhaleDensity, habitat: Habitat) -> None:
    states = sample_whales(env, 4000, seed=11, density=density, habitat=habitat, max_depth_m=100.0)
    d = states.depth_m
    assert (d <= 20.0).mean() >= 0.7
    assert d.max() <= 100.0
    assert d.min() >= SRKW_DEPTH.min_depth_m
    assert (d > 50.0).mean() > 0.02  # the deep tail exists
    seabed = habitat.seabed_m(states.x_m, states.y_m)
    assert np.all(d <= np.maximum(seabed - 1.0, SRKW_DEPTH.min_depth_m) + 1e-9)
    shallow = sample_whales(env, 500, seed=11, density=density, habitat=habitat, max_depth_m=60.0)
    assert shallow.depth_m.max() <= 60.0
    raw = SRKW_DEPTH.sample(50_000, np.random.default_rng(1))
    assert raw.max() <= 201.0
    assert (raw >= 100).mean() == pytest.approx(SRKW_DEPTH.fraction_deeper(100.0), abs=0.003)
    assert 0.005 < SRKW_DEPTH.fraction_deeper(100.0) < 0.05


# ------------------------------------------------------------------- motion
@pytest.mark.parametrize("motion", ["linear", "ou"])
def test_tracks_never_cross_land(
    motion: str, tracks_12h: dict[str, WhaleTracks], env: Environment, habitat: Habitat
) -> None:
    tracks = tracks_12h[motion]
    xy = tracks.xy_m
    assert xy.shape == (40, TIMES_12H.size, 2)
    assert tracks.depth_m.shape == (40, TIMES_12H.size)
    assert habitat.valid_points(xy[..., 0], xy[..., 1]).all()
    segments = shapely.linestrings(np.stack([xy[:, :-1], xy[:, 1:]], axis=2).reshape(-1, 2, 2))
    assert not shapely.intersects(env.coastline.land_utm, segments).any()
    assert tracks.avoidance_events.sum() > 0  # the coast was actually met
    assert np.median(tracks.distance_m()) > 20_000.0
    seabed = habitat.seabed_m(xy[..., 0], xy[..., 1])
    assert np.all(tracks.depth_m <= np.maximum(seabed - 1.0, 1.0) + 1e-9)


def test_linear_velocity_constant_until_the_coast(tracks_12h: dict[str, WhaleTracks]) -> None:
    tracks = tracks_12h["linear"]
    free = tracks.avoidance_events == 0
    assert free.any()
    v = tracks.velocity_m_s[free]
    assert np.allclose(v, v[:, :1, :])
    step = np.diff(tracks.xy_m[free], axis=1) / 60.0
    assert np.allclose(step, v[:, 1:, :], atol=1e-6)


def test_linear_speed_and_heading_distribution() -> None:
    n = 3000
    st = WhaleStates(np.zeros(n), np.zeros(n), np.full(n, 5.0))
    tr = simulate_tracks(st, [0.0, 60.0], LinearMotion(), None, seed=4)
    v = tr.velocity_m_s[:, 0]
    speed = np.hypot(v[:, 0], v[:, 1])
    assert 1.5 < np.median(speed) < 1.7
    assert speed.min() >= 0.3 and speed.max() <= 4.0
    assert abs(np.mean(v[:, 0] / speed + 1j * v[:, 1] / speed)) < 0.06  # uniform heading


@pytest.mark.parametrize("tau_s", [300.0, 1200.0])
def test_ou_statistics(tau_s: float) -> None:
    n, dt, hours = 1000, 60.0, 4.0
    model = OUMotion(tau_s=tau_s)
    st = WhaleStates(np.zeros(n), np.zeros(n), np.full(n, 5.0))
    tr = simulate_tracks(st, np.arange(0.0, hours * 3600 + 1, dt), model, None, seed=2)
    v = tr.velocity_m_s
    power = (v**2).sum(-1).mean()

    def acf(lag_s: float) -> float:
        k = round(lag_s / dt)
        return float((v[:, :-k] * v[:, k:]).sum(-1).mean() / power)

    assert acf(tau_s) == pytest.approx(np.exp(-1.0), abs=0.04)
    assert acf(3 * tau_s) == pytest.approx(np.exp(-3.0), abs=0.04)
    assert np.hypot(v[..., 0], v[..., 1]).mean() == pytest.approx(model.mean_speed_m_s, rel=0.05)
    # position spread of an integrated stationary OU velocity
    T = hours * 3600.0
    expected = 2 * model.sigma_m_s**2 * tau_s * (T - tau_s * (1 - np.exp(-T / tau_s)))
    assert tr.xy_m[:, -1].var(axis=0).mean() == pytest.approx(expected, rel=0.15)


def test_static_whales_stay(start: WhaleStates, habitat: Habitat) -> None:
    tr = simulate_tracks(start, TIMES_12H[:30], StaticMotion(), habitat, seed=0)
    assert np.array_equal(tr.xy_m, np.repeat(start.xy_m[:, None, :], 30, axis=1))
    assert np.allclose(tr.depth_m, start.depth_m[:, None])


def test_deterministic_for_a_seed(env: Environment, density: WhaleDensity, habitat: Habitat) -> None:
    a = sample_whales(env, 6, seed=21, density=density, habitat=habitat)
    b = sample_whales(env, 6, seed=21, density=density, habitat=habitat)
    c = sample_whales(env, 6, seed=22, density=density, habitat=habitat)
    assert np.array_equal(a.xy_m, b.xy_m) and np.array_equal(a.depth_m, b.depth_m)
    assert not np.allclose(a.xy_m, c.xy_m)
    times = TIMES_12H[:121]
    for name in ("linear", "ou"):
        t1 = simulate_tracks(a, times, motion_model(name), habitat, seed=5)
        t2 = simulate_tracks(a, times, motion_model(name), habitat, seed=5)
        t3 = simulate_tracks(a, times, motion_model(name), habitat, seed=6)
        assert np.array_equal(t1.xy_m, t2.xy_m) and np.array_equal(t1.depth_m, t2.depth_m)
        assert not np.allclose(t1.xy_m[:, -1], t3.xy_m[:, -1])


@pytest.mark.parametrize("name", ["linear", "ou"])
def test_head_of_a_longer_simulation_is_the_shorter_simulation(
    name: str, start: WhaleStates, habitat: Habitat, tracks_12h: dict[str, WhaleTracks]
) -> None:
    """The motion is causal: the first 6 h of the 12 h tracks are the 6 h simulation, bit for bit,
    avoidance counts included (what lets a plan simulate past its ETA for later what-ifs)."""
    n = 361
    short = simulate_tracks(start, TIMES_12H[:n], motion_model(name), habitat, seed=7)
    head = tracks_12h[name].head(n)
    assert np.array_equal(head.times_s, short.times_s) and np.array_equal(head.xy_m, short.xy_m)
    assert np.array_equal(head.depth_m, short.depth_m)
    assert np.array_equal(head.velocity_m_s, short.velocity_m_s)
    assert np.array_equal(head.avoidance_events, short.avoidance_events)
    assert short.avoidance_events.sum() < tracks_12h[name].avoidance_events.sum()  # counted over 6 h only
    with pytest.raises(MuteError, match=r"do not record avoidance per step"):
        tracks_12h[name].at_times(TIMES_12H[::2]).head(10)


def test_start_on_land_is_refused(habitat: Habitat) -> None:
    x, y = point_xy(48.9, -124.5)  # Vancouver Island interior
    with pytest.raises(MuteError, match="not in water"):
        simulate_tracks(WhaleStates(np.array([x]), np.array([y]), np.array([5.0])), TIMES_12H[:3],
                        LinearMotion(), habitat)  # fmt: skip
    with pytest.raises(MuteError, match="fixed whale 1"):
        fixed_whales([(48.9, -124.5, 1.0)], habitat)
    with pytest.raises(MuteError, match="below the seabed"):
        fixed_whales([(48.646343, -123.313054, 250.0)], habitat)


# ----------------------------------------------------------------- scenario
def test_whales_for_scenario(env: Environment, density: WhaleDensity) -> None:
    kde = load_scenario(SCENARIOS_DIR / "C1M2.yaml")
    times = np.linspace(0.0, kde.voyage.eta_h * 3600.0, kde.voyage.n_legs + 1)
    tr = whales_for_scenario(kde, env, times, density=density)
    n = kde.whales.count
    assert tr.xy_m.shape == (n, times.size, 2) and tr.depth_m.shape == (n, times.size)
    assert tr.motion == kde.whales.motion
    assert tr.info["kde"]["bandwidth_m"] == density.bandwidth_m
    again = whales_for_scenario(kde, env, times, density=density)
    assert np.array_equal(tr.xy_m, again.xy_m)
    ou = kde.model_copy(update={"whales": kde.whales.model_copy(update={"motion": "ou"})})
    tr_ou = whales_for_scenario(ou, env, times, density=density)
    assert np.array_equal(tr_ou.xy_m[:, 0], tr.xy_m[:, 0])  # motion never moves the start
    assert not np.allclose(tr_ou.xy_m[:, -1], tr.xy_m[:, -1])

    fixed = load_scenario(SCENARIOS_DIR / "C1M1.yaml")
    tr_f = whales_for_scenario(fixed, env, times)
    w = fixed.whales.fixed[0]
    lat, lon = tr_f.latlon()
    assert lat[0, 0] == pytest.approx(w.lat, abs=1e-7) and lon[0, 0] == pytest.approx(w.lon, abs=1e-7)
    assert np.all(tr_f.xy_m == tr_f.xy_m[:, :1])
    assert np.all(tr_f.depth_m == w.depth_m)


# ---------------------------------------------------------------------- CLI
def test_cli_sample_json(density: WhaleDensity, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["whales", "sample", "--n", "3", "--seed", "1", "--hours", "1", "--motion", "ou", "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["n_whales"] == 3 and doc["motion"] == "ou"
    assert doc["bandwidth_m"] == pytest.approx(density.bandwidth_m)
    assert len(doc["whales"]) == 3
    for whale in doc["whales"]:
        track = whale["track"]
        assert len(track) == 61
        assert set(track[0]) == {"t_s", "lat", "lon", "depth_m"}
        assert track[0]["t_s"] == 0 and track[-1]["t_s"] == 3600
        assert all(48.0 < p["lat"] < 49.6 and -125.3 < p["lon"] < -122.1 for p in track)
        assert all(1.0 <= p["depth_m"] <= 100.0 for p in track)
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out) == doc  # deterministic


def test_cli_sample_text(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["whales", "sample", "--n", "2", "--hours", "0.5", "--step-s", "300"]) == 0
    out = capsys.readouterr().out
    assert "KDE bandwidth" in out and len(out.strip().splitlines()) == 5


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--n", "0"], "argument --n: must be 1-1000, got 0"),
        (["--hours", "0"], "argument --hours: must be > 0 and <= 100 h, got 0"),
        (["--hours", "-2"], "argument --hours: must be > 0 and <= 100 h, got -2"),
        (["--step-s", "0"], "argument --step-s: must be >= 1 and <= 3600 s, got 0"),
        (["--step-s", "1e-9"], "argument --step-s: must be >= 1 and <= 3600 s, got 1e-9"),
        (["--n", "1000", "--hours", "100", "--step-s", "1"], "more than 5000000 samples"),
    ],
)
def test_cli_bad_input(extra: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["whales", "sample", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error: " in err[0] and message in err[0]


def test_cli_unknown_motion_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["whales", "sample", "--motion", "teleport"]) == 2


@pytest.mark.slow
def test_cli_map_writes_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "whales.png"
    argv = [
        "whales",
        "map",
        "--out",
        str(out),
        "--n",
        "3",
        "--hours",
        "2",
        "--dpi",
        "30",
        "--grid-step",
        "10",
    ]
    assert main(argv) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out) in capsys.readouterr().out


def test_whale_ids_and_the_trail_of_each_whale_by_id() -> None:
    from mute_console.sim.state import WhalesState, whale_trails
    from mute_console.whales.ids import by_whale_id, whale_id, whale_ids

    assert whale_id(0) == "W1" and whale_ids(3) == ("W1", "W2", "W3")
    assert by_whale_id(np.array([100.5, 99.0])) == {"W1": 100.5, "W2": 99.0}

    def state(t: float, ids: tuple[str, ...], xy: list[list[float]]) -> WhalesState:
        n = len(ids)
        z = np.zeros(n)
        return WhalesState(
            t_s=t, ids=ids, xy_m=np.array(xy, float), lat=z, lon=z, depth_m=z, received_db=z,
            received_band_db=np.zeros((n, 1)), cumulative_sel_db=z,
        )  # fmt: skip

    states = [state(0.0, ("W1", "W2"), [[0, 0], [5, 5]]), state(60.0, ("W2", "W3"), [[6, 6], [9, 9]])]
    trails = whale_trails(states, ("W1", "W2", "W3"))
    assert trails.shape == (3, 2, 2)
    np.testing.assert_array_equal(trails[1], [[5, 5], [6, 6]])
    assert np.isnan(trails[0, 1]).all() and np.isnan(trails[2, 0]).all()
    np.testing.assert_array_equal(trails[2, 1], [9, 9])
