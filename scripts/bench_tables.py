"""Markdown tables of the reconstruction benchmarks, from their CSVs (for docs/benchmarks.md).

    python scripts/bench_tables.py [--reconstruction docs/bench_reconstruction.csv] [--unseen docs/bench_unseen.csv]
"""

import argparse
import csv
import statistics


def reconstruction_table(path):
    rows = list(csv.DictReader(open(path)))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    out = ["| method | fit (s, median) | Dr.Jit eval (ms per 10⁶ directions, median) | leave-one-out max "
           "(% of peak, worst file) | leave-one-out RMS (%, median) | bilinear model max (% of peak, worst) | "
           "bilinear model 99th pct. (%, worst) | peak × (worst) | flux error (%, worst) | memory (KB, largest) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for m in methods:
        sel = [r for r in rows if r["method"] == m]
        f = lambda k: [float(r[k]) for r in sel]
        worst_flux = max(f("flux_err_pct"), key=abs)
        out.append(f"| {m} | {statistics.median(f('fit_s')):.3f} | {1e3 * statistics.median(f('eval_us_per_query')):.1f} | "
                   f"{max(f('loo_max_pct')):.2f} | {statistics.median(f('loo_rms_pct')):.2f} | "
                   f"{max(f('model_dev_max_pct')):.2f} | {max(f('model_dev_p99_pct')):.2f} | {max(f('overshoot')):.3f} | "
                   f"{worst_flux:+.2f} | {max(f('memory_bytes')) / 1024:.1f} |")
    return "\n".join(out)


def unseen_table(path):
    rows = list(csv.DictReader(open(path)))
    keys = [("measured_max_pct", "measured directions, max error (% of peak)"),
            ("model_max_pct", "bilinear model, max deviation (%)"),
            ("model_p99_pct", "bilinear model, 99th percentile (%)"),
            ("model_median_pct", "bilinear model, median (%)"),
            ("flux_err_pct", "flux of the evaluated solid − zonal (%)"),
            ("overshoot", "largest value / file peak"),
            ("fit_s", "fit time (s)")]
    out = [f"| over {len(rows)} files | min | median | max |", "|---|---|---|---|"]
    for k, label in keys:
        v = [float(r[k]) for r in rows]
        out.append(f"| {label} | {min(v):.3f} | {statistics.median(v):.3f} | {max(v):.3f} |")
    changed = [r for r in rows if r["declared"] != r["fitted"]]
    out.append("")
    out.append("Symmetry found in the data that the file does not declare: " +
               ", ".join(f"{r['file']} ({r['declared']} → {r['fitted']})" for r in changed) + ".")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--reconstruction", default="docs/bench_reconstruction.csv")
    ap.add_argument("--unseen", default="docs/bench_unseen.csv")
    args = ap.parse_args()
    print(reconstruction_table(args.reconstruction))
    print()
    print(unseen_table(args.unseen))


if __name__ == "__main__":
    main()
