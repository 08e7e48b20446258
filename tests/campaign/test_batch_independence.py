"""Every value a run stores is computed the same way whatever batch computed it: one run alone, inside chunks of
several sizes, and re-flown from its campaign, every stored column equal to the bit (the configuration disperses the
entry state, the sensors and the atmosphere's shape, so that every column a run can store is exercised)."""
import numpy as np
import pandas as pd
import pytest

from entryguide.campaign.handle import Campaign
from entryguide.campaign.plan import campaign_inputs, plan_with
from entryguide.campaign.run import run_campaign
from entryguide.config.parse import config_from_dict
from entryguide.flight.simulate import fly_many, terminal_table
from entryguide.plugin.registry import get
from entryguide.report.terminal import mismatches

RUNS = 12
CONFIG = {
    "montecarlo": {"runs": RUNS, "laws": ["nussbaum", "apollo"]},
    "dispersions": {"entry_speed": {"low_ms": -5.0, "high_ms": 5.0},
                    "entry_flight_path": {"distribution": "normal", "sigma_deg": 0.05}},
    "sensors": {"drag_bias": {"low_ms2": -0.01, "high_ms2": 0.01}, "altitude": {"distribution": "normal", "sigma_m": 50.0}},
    "atmosphere": {"perturbation": {"model": "gauss-markov", "sigma_pct": 5.0, "correlation_km": 10.0}},
}


def _table(setup, law, inputs, reference) -> pd.DataFrame:
    return pd.DataFrame(terminal_table(setup, fly_many(setup, law, inputs, reference)[0], law))


@pytest.fixture(scope="module")
def config():
    return config_from_dict(CONFIG)


@pytest.mark.parametrize("law", ["nussbaum", "apollo"])
def test_a_run_alone_and_in_batches_of_several_sizes_stores_the_same_bits(config, law):
    setup, reference, _, inputs = campaign_inputs(config)
    spec = get(law)
    whole = _table(setup, spec, inputs, reference)
    for size in (1, 5, 7):
        parts = [_table(setup, spec, inputs[a:a + size], reference) for a in range(0, RUNS, size)]
        pd.testing.assert_frame_equal(pd.concat(parts, ignore_index=True), whole, check_exact=True)


@pytest.mark.slow
def test_campaigns_of_other_chunk_sizes_store_the_same_runs_and_each_refly_matches_every_field(config, tmp_path):
    """Chunks of 1, 5 and 12 runs (a kernel batch each): runs.parquet equal column by column, exactly; and every run
    re-flown alone (`single --from`) equals its stored row in every field it flies."""
    flown = []
    for size in (1, 5, 12):
        sized = config_from_dict({**CONFIG, "montecarlo": {**CONFIG["montecarlo"], "chunk_size": size}})
        flown.append(run_campaign(plan_with(sized), tmp_path / f"c{size}", workers=1, progress=False).runs)
    for other in flown[1:]:
        pd.testing.assert_frame_equal(other, flown[0], check_exact=True)
    campaign = Campaign(tmp_path / "c5")
    for law in campaign.laws:
        for run in range(RUNS):
            stored = campaign.stored_run(run, law)
            assert mismatches(campaign.refly(run, law), stored) == [], (law, run)
    assert np.isfinite(flown[0]["along_track_miss_km"]).all()
