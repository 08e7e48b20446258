"""The paper's Table 3 as printed (proposed law = ``nussbaum``, "the law in [Yan]" = ``hgogl``), km."""

PAPER_TABLE3 = {
    ("nussbaum", "downrange_error_km"): {"min": 0.0141, "max": 21.5357, "mean": 4.0354, "std": 5.9681},
    ("hgogl", "downrange_error_km"): {"min": -0.0191, "max": 26.2333, "mean": 2.4492, "std": 7.3655},
    ("nussbaum", "altitude_error_km"): {"min": 0.000682, "max": 1.4304, "mean": 0.4576, "std": 0.3247},
    ("hgogl", "altitude_error_km"): {"min": 0.000311, "max": 4.5474, "mean": 0.7056, "std": 1.0129},
}
PAPER_LAWS = ("nussbaum", "hgogl")  #: the two laws of the paper's comparison (its claims, its Table 3)

TABLE3_NOTE = ("The paper's altitude minima (0.000682 and 0.000311 km against means of 0.46 and 0.71 km) and the "
               "proposed law's downrange minimum (0.0141 km) look like statistics of the absolute error, while the "
               "HGOGL downrange minimum (-0.0191 km) is signed: compare each paper row with the one of ours it "
               "resembles. Why the spreads differ is in *What bounds the miss*.")
