"""Active acquisition (reasoning/acquire.py): the choice is the best safe candidate by the
criterion, unsafe candidates only when nothing is safe (least risky by the mean); severity is learned from severe labels;
settings are validated with the field named; conditioning reuses hyperparameters exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.stats import norm

from bench.active_variants import RESEARCH_FIELDS, ResearchSettings
from execplain.reasoning import learn_model
from execplain.reasoning.acquire import (
    AcquisitionSettings,
    Scores,
    cap_length_scales,
    condition,
    criterion_at,
    default_settings,
    fit_acquisition_models,
    kappa_at,
    ranking_model,
    score_candidates,
    select,
    select_batch,
    why,
)
from execplain.reasoning.success import fit_success_model
from execplain.reasoning.suggest import local_candidates, suggest_parameters
from execplain.rules.errors import InputError
from execplain.rules.spec import load_action
from execplain.sim.active import sampler_frame
from execplain.sim.executors import PULL_SPEED
from execplain.sim.scenarios import PullTraining
from tests.synthetic import grasp_experiences


def _toy(seed: int = 0, n: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1-D: success in [0.3, 0.6], severe above 0.8 (like a grasp pushed into the furniture)."""
    x = np.random.default_rng(seed).uniform(0, 1, (n, 1))
    return x, ((x[:, 0] > 0.3) & (x[:, 0] < 0.6)).astype(float), (x[:, 0] > 0.8).astype(float)


finite = st.floats(-1, 2, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    score=arrays(float, 12, elements=finite),
    risk=arrays(float, 12, elements=st.floats(0, 1)),
    std=arrays(float, 12, elements=st.floats(0, 0.5)),
    count=st.integers(1, 12),
)
def test_select_takes_the_best_safe_candidates_then_the_least_risky(score, risk, std, count):
    safe = risk + std <= 0.4
    s = Scores(score, std, risk, std, safe, score)
    chosen = select(s, count)
    assert len(set(chosen.tolist())) == count
    n_safe = int(safe.sum())
    head, tail = chosen[: min(count, n_safe)], chosen[min(count, n_safe) :]
    assert safe[head].all() and not safe[tail].any()
    if n_safe and head.size:  # no safe candidate left out scores above a chosen one
        left = np.setdiff1d(np.flatnonzero(safe), head)
        assert left.size == 0 or score[left].max() <= score[head].min()
    if tail.size:  # then the least risky by the risk's mean (ties by its upper bound)
        others = np.setdiff1d(np.flatnonzero(~safe), tail)
        assert others.size == 0 or risk[others].min() >= risk[tail].max()
        assert (np.diff(risk[tail]) >= 0).all()


def test_with_nothing_safe_a_known_severe_point_is_not_preferred_to_an_uncertain_one():
    """A severe point seen before (risk 1 +- 0.01) must not win over an unseen one (0.84 +- 0.31):
    the upper bound alone (1.01 < 1.15) would pick the known severe point again."""
    s = Scores(np.zeros(2), np.zeros(2), np.array([1.0, 0.84]), np.array([0.01, 0.31]), np.zeros(2, dtype=bool), np.zeros(2))
    assert select(s, 1)[0] == 1


def test_the_severity_model_keeps_the_choice_away_from_severe_failures():
    X, y, severe = _toy()
    models = fit_acquisition_models(X, y, severe)
    grid = np.linspace(0, 1, 201)[:, None]
    s = score_candidates(models, grid, AcquisitionSettings())
    assert models.severity is not None
    assert not s.safe[grid[:, 0] > 0.85].any()  # where severe failures were seen
    assert s.safe[(grid[:, 0] > 0.35) & (grid[:, 0] < 0.55)].all()
    best = grid[select(s, 1)[0], 0]
    assert best < 0.8


def test_without_severe_labels_nothing_is_avoided():
    X, y, _ = _toy()
    models = fit_acquisition_models(X, y, np.zeros(len(y)))
    s = score_candidates(models, np.linspace(0, 1, 11)[:, None], AcquisitionSettings())
    assert models.severity is None and s.safe.all() and not s.risk_mean.any()


@pytest.mark.parametrize("criterion", ["ucb", "straddle", "std", "alternate"])
def test_each_criterion_is_its_formula(criterion):
    X, y, severe = _toy(1)
    models = fit_acquisition_models(X, y, severe)
    grid = np.linspace(0, 1, 51)[:, None]
    st_ = AcquisitionSettings(criterion=criterion, kappa=2.0, length_scale_cap=0.0)
    s = score_candidates(models, grid, st_, episode=3)
    m, sd = models.success.predict(grid)
    formula = {"ucb": m + 2 * sd, "straddle": 2 * sd - np.abs(m - 0.5), "std": sd}
    expected = formula["straddle" if criterion == "alternate" else criterion]  # alternate: odd episodes straddle
    np.testing.assert_allclose(s.score, expected)
    if criterion == "alternate":
        np.testing.assert_allclose(score_candidates(models, grid, st_, episode=4).score, formula["ucb"])
    assert why(s, 0, st_).count("predicted severe risk") == 1


def test_conditioning_reuses_hyperparameters_and_equals_a_fresh_factorisation():
    X, y, severe = _toy(2)
    first = fit_acquisition_models(X[:30], y[:30], severe[:30])
    again = fit_acquisition_models(X, y, severe, previous=first, refit=False)
    assert again.success.constant == first.success.constant
    np.testing.assert_array_equal(again.success.length_scale, first.success.length_scale)
    direct = condition(first.success, X, y)
    np.testing.assert_allclose(again.success.predict(X)[0], direct.predict(X)[0])
    refit = fit_success_model(X, y, restarts=0)
    np.testing.assert_allclose(fit_acquisition_models(X, y, severe).success.predict(X)[0], refit.predict(X)[0])


@pytest.mark.parametrize(
    "field,value",
    [
        ("criterion", "greedy"),
        ("kappa", -1.0),
        ("max_risk", float("nan")),
        ("bootstrap", 0),
        ("candidates", 1.5),
        ("frame", "polar"),
        ("risk_cap", "yes"),
        ("exploit_from", -1),
        ("exploit_kappa", -0.5),
        ("on_policy_from", True),
        ("front_margin", float("inf")),
        ("fit_restarts", 1.5),
        ("level", -0.1),
        ("level", 1.5),
    ],
)
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(InputError) as err:
        (ResearchSettings if field in RESEARCH_FIELDS else AcquisitionSettings)(**{field: value})
    assert err.value.field == field


def test_the_measured_variants_are_not_production_options():
    assert not set(RESEARCH_FIELDS) & set(AcquisitionSettings.__dataclass_fields__)
    with pytest.raises(TypeError):
        AcquisitionSettings(exploit_from=3)  # type: ignore[call-arg]


def test_mismatched_labels_are_refused():
    with pytest.raises(InputError):
        fit_acquisition_models(np.zeros((3, 1)), np.zeros(2), np.zeros(3))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(4, 300), ls=st.floats(1e-3, 100.0))
def test_local_candidates_stay_within_the_bounds(seed, n, ls):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (7, 3))
    low, high = np.array([-0.4, -0.2]), np.array([0.4, 0.3])
    c = local_candidates(X, np.full(3, ls), low, high, [0, 2], rng, n)
    assert c.shape == (n, 2) and (c >= low).all() and (c <= high).all()


def test_capping_length_scales_only_shortens_them():
    X, y, _ = _toy(3)
    f = fit_success_model(np.column_stack([X, np.zeros(len(y))]), y, restarts=0)
    capped = cap_length_scales(f, np.array([0.01, 0.0]))
    assert capped.length_scale[0] == min(f.length_scale[0], 0.01) and capped.length_scale[1] == f.length_scale[1]
    assert cap_length_scales(f, np.array([np.inf, 0.0])) is f


def test_default_settings_follow_the_action_kind():
    assert default_settings("free").criterion == "straddle"
    assert default_settings("constrained").criterion == "ucb"
    assert default_settings("free").bootstrap == 5 and default_settings("constrained").bootstrap == 2
    assert default_settings("free").frame == "features" and default_settings("constrained").frame == "sampler"


@pytest.mark.parametrize("criterion", ["ei", "staged"])
def test_ei_and_staged_are_their_formulas(criterion):
    X, y, severe = _toy(5)
    models = fit_acquisition_models(X, y, severe)
    grid = np.linspace(0, 1, 51)[:, None]
    st_ = AcquisitionSettings(criterion=criterion, kappa=1.5, length_scale_cap=0.0)
    s = score_candidates(models, grid, st_)
    m, sd = models.success.predict(grid)
    if criterion == "ei":
        z = (m - m.max()) / sd
        np.testing.assert_allclose(s.score, sd * (z * norm.cdf(z) + norm.pdf(z)), rtol=1e-9, atol=1e-12)
        assert s.criterion == "ei" and why(s, 0, st_).startswith("F's success may rise most here")
    else:  # F reaches 1/2 on this grid: straddle; below it everywhere: ucb
        assert m.max() >= 0.5 and s.criterion == "straddle"
        np.testing.assert_allclose(s.score, 1.5 * sd - np.abs(m - 0.5))
        low = score_candidates(models, np.linspace(0.85, 1.0, 11)[:, None], st_)
        assert low.criterion == "ucb" and low.f_mean.max() < 0.5


def test_a_capped_severity_model_does_not_spread_one_severe_label_over_a_whole_dimension():
    """Context c in {0, 1}, duration d: one severe failure at (0, 0.8) among successes at c = 1.
    A severity GP that never saw d matter (long length scale along d) calls every d at c = 0
    severe; with risk_cap its length scale along d is capped by the candidates' range."""
    X = np.array([[1.0, 0.1], [1.0, 0.5], [1.0, 0.9], [0.0, 0.8], [1.0, 0.3]])
    y, severe = np.array([1.0, 1.0, 1.0, 0.0, 1.0]), np.array([0.0, 0.0, 0.0, 1.0, 0.0])
    models = fit_acquisition_models(X, y, severe)
    assert models.severity is not None and models.severity.length_scale[1] > 1.0  # d looks irrelevant to it
    cands = np.column_stack([np.zeros(21), np.linspace(0, 1, 21)])
    plain = score_candidates(models, cands, AcquisitionSettings())
    capped = score_candidates(models, cands, AcquisitionSettings(risk_cap=True))
    far = cands[:, 1] < 0.3
    assert plain.risk_mean[far].min() > 0.5 and capped.risk_mean[far].max() < plain.risk_mean[far].min()
    assert capped.risk_mean[np.argmin(np.abs(cands[:, 1] - 0.8))] > 0.5  # still risky where it happened


def test_the_sampler_frame_is_the_offset_from_the_nominal_pull_time():
    X = np.array([[0.2, 0.0, 0.0, 0.27, 2.5], [-0.01, 0.0, 0.0, 0.06, 0.4]])
    out = PullTraining().frame(["rel_x", "rel_y", "rel_z", "edge_distance", "duration"], X)  # the paper's features
    np.testing.assert_allclose(out[:, 4], [2.5 - 0.2 / PULL_SPEED, 0.4])
    np.testing.assert_array_equal(out[:, :4], X[:, :4])
    np.testing.assert_array_equal(sampler_frame("pull_cup", X), X)  # the shipped pull's F already sees the offset
    np.testing.assert_array_equal(sampler_frame("drawer_handle", X), X)


def _batch_setup(seed: int, m: int, dup: int):
    """F and the severity GP on the 1-D toy; m candidates in [0, 1] with ``dup`` repeated rows."""
    X, y, severe = _toy(seed % 7)
    models = fit_acquisition_models(X, y, severe)
    rng = np.random.default_rng(seed)
    Xc = rng.uniform(0, 1, (m, 1))
    if dup:
        Xc[-dup:] = Xc[:dup]
    st_ = AcquisitionSettings(criterion="ucb", length_scale_cap=0.0)
    return ranking_model(models.success, Xc, st_), Xc, score_candidates(models, Xc, st_), st_


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), m=st.integers(2, 60), count=st.integers(1, 12), dup=st.integers(0, 10))
def test_a_batch_is_distinct_safe_first_and_starts_with_the_single_best(seed, m, count, dup):
    f, Xc, s, st_ = _batch_setup(seed, m, min(dup, m // 2))
    distinct = np.unique(Xc, axis=0).shape[0]
    if count > distinct:
        with pytest.raises(InputError) as err:
            select_batch(f, Xc, s, st_, count)
        assert err.value.field == "count"
        return
    b = select_batch(f, Xc, s, st_, count)
    assert b.index.shape == (count,) and np.unique(Xc[b.index], axis=0).shape[0] == count  # pairwise distinct points
    n_safe = np.unique(Xc[s.safe], axis=0).shape[0]
    assert s.safe[b.index[: min(count, n_safe)]].all()  # safe ones while any is left
    if n_safe:
        assert b.index[0] == select(s, 1)[0] or s.score[b.index[0]] == s.score[select(s, 1)[0]]
    # conditioning on more picks only lowers F's std, and a pick's std is the model's own at the first
    assert b.std_given_earlier[0] == pytest.approx(s.f_std[b.index[0]], abs=1e-9)
    assert (b.std_given_earlier <= s.f_std[b.index] + 1e-9).all()


def test_a_batch_spreads_where_the_top_by_the_criterion_clusters():
    X, y, severe = _toy(3)
    models = fit_acquisition_models(X, y, severe)
    Xc = np.linspace(0, 1, 401)[:, None]
    st_ = AcquisitionSettings(criterion="std", length_scale_cap=0.0)
    s = score_candidates(models, Xc, st_)
    top = Xc[select(s, 5), 0]
    batch = Xc[select_batch(ranking_model(models.success, Xc, st_), Xc, s, st_, 5).index, 0]
    gap = lambda v: np.diff(np.sort(v)).min()  # noqa: E731
    assert gap(top) <= 0.01  # five neighbours on the grid
    assert gap(batch) > 5 * gap(top)


def test_the_believer_update_equals_refitting_on_the_fantasy():
    """After one pick, the std the batch uses is F's std conditioned on (x_pick, F's mean there)."""
    X, y, severe = _toy(4)
    models = fit_acquisition_models(X, y, np.zeros(len(y)))
    Xc = np.linspace(0, 1, 101)[:, None]
    st_ = AcquisitionSettings(criterion="std", length_scale_cap=0.0)
    s = score_candidates(models, Xc, st_)
    b = select_batch(models.success, Xc, s, st_, 2)
    j = b.index[0]
    fantasy = models.success.add(Xc[j : j + 1], models.success.predict(Xc[j : j + 1], clip=False)[0])
    _, std = fantasy.predict(Xc)
    assert b.std_given_earlier[1] == pytest.approx(std[b.index[1]], rel=1e-6, abs=1e-9)
    assert b.index[1] == int(np.argmax(std))


@settings(max_examples=80, deadline=None)
@given(
    start=st.integers(0, 30),
    episode=st.integers(0, 40),
    criterion=st.sampled_from(["straddle", "std", "alternate", "ei"]),
    kappa=st.floats(0, 3),
    exploit_kappa=st.floats(0, 3),
)
def test_the_exploitation_phase_is_ucb_from_its_episode_on(start, episode, criterion, kappa, exploit_kappa):
    """exploit_from > 0: every episode from that index on is ucb with exploit_kappa; 0 never changes the criterion."""
    st_ = ResearchSettings(criterion=criterion, kappa=kappa, exploit_from=start, exploit_kappa=exploit_kappa)
    plain = AcquisitionSettings(criterion=criterion, kappa=kappa)
    exploiting = start > 0 and episode >= start
    assert criterion_at(st_, episode) == ("ucb" if exploiting else criterion_at(plain, episode))
    assert kappa_at(st_, episode) == (exploit_kappa if exploiting else kappa)


def test_an_exploiting_episode_scores_mean_plus_exploit_kappa_std():
    X, y, severe = _toy(3)
    models = fit_acquisition_models(X, y, severe)
    grid = np.linspace(0, 1, 41)[:, None]
    st_ = ResearchSettings(criterion="straddle", kappa=2.0, exploit_from=10, exploit_kappa=0.5)
    m, sd = ranking_model(models.success, grid, st_).predict(grid)
    late, early = score_candidates(models, grid, st_, episode=12), score_candidates(models, grid, st_, episode=9)
    assert late.criterion == "ucb" and early.criterion == "straddle"
    np.testing.assert_allclose(late.score, m + 0.5 * sd)
    np.testing.assert_allclose(early.score, 2.0 * sd - np.abs(m - 0.5))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), m=st.integers(1, 30), data=st.data())
def test_taking_scores_keeps_each_candidates_row(seed, m, data):
    rng = np.random.default_rng(seed)
    s = Scores(
        rng.uniform(0, 1, m),
        rng.uniform(0, 0.5, m),
        rng.uniform(0, 1, m),
        rng.uniform(0, 0.3, m),
        rng.uniform(0, 1, m) < 0.5,
        rng.normal(size=m),
        "ucb",
    )
    index = np.asarray(data.draw(st.lists(st.integers(0, m - 1), min_size=1, max_size=m)))
    t = s.take(index)
    for name in ("f_mean", "f_std", "risk_mean", "risk_std", "safe", "score"):
        np.testing.assert_array_equal(getattr(t, name), getattr(s, name)[index])
    assert t.criterion == "ucb" and index[select(t)[0]] in index


@pytest.mark.slow  # over half a second on a quiet machine: the full lane
@settings(max_examples=40, deadline=None)
@given(level=st.floats(0, 1), kappa=st.floats(0, 3))
def test_straddle_seeks_the_boundary_of_its_level(level, kappa):
    """straddle at ``level``: kappa std - |mean - level|; at equal std the candidate whose mean is nearest the level wins."""
    X, y, severe = _toy(4)
    models = fit_acquisition_models(X, y, severe)
    grid = np.linspace(0, 1, 31)[:, None]
    st_ = ResearchSettings(criterion="straddle", kappa=kappa, level=level, length_scale_cap=0.0)
    m, sd = models.success.predict(grid)
    np.testing.assert_allclose(score_candidates(models, grid, st_).score, kappa * sd - np.abs(m - level))


def test_suggest_on_a_sparse_model_names_the_model():
    """From Python the error names the model handed in (REST maps it to the path's model_id)."""
    model = learn_model(load_action("grasp_handle"), grasp_experiences(40, seed=2), "drawer_handle", max_exact=10)
    assert model.success_model.kind == "sparse"
    with pytest.raises(InputError) as err:
        suggest_parameters(model, {"handle_min": [0.71, -0.21, 0.58], "handle_max": [0.89, 0.18, 0.69]})
    assert err.value.field == "model" and "sparse" in err.value.message
