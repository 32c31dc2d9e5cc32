#!/usr/bin/env python3
"""Prints the markdown tables of docs/EVALUATION.md "Results" from a footfall-replay report.json
(every built-in scenario: `footfall-replay --all-scenarios`), so that the document is regenerated
from a real run, never typed:

    python3 tests/replay/evaluation_tables.py docs/replay/report.json
"""
import json
import sys


def pct(x):
    return f"{100.0 * x:.1f}%"


def cm(x):
    return f"{100.0 * x:.2f}"


def row(name, source, c):
    return (f"| {name} | {c['name']} | {source} | {pct(c['penetration_frames_ratio'])} "
            f"({100.0 * c['max_penetration_m']:.1f}) | {pct(c['float_frames_ratio'])} | "
            f"{cm(c['sliding_m_p95'])} | {cm(c['jitter_m_p99'])} | "
            f"{pct(c['overreach_frames_ratio'])} | {pct(c['skating_ratio'])} |")


def all_scenarios(report):
    out = ["| scenario | configuration | contact | pen (max cm) | float | slide p95 | jitter p99 "
           "| over | skate |", "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for s in report["scenarios"]:
        derived = {c["name"]: c for c in s["configurations"]}
        curve = {c["name"]: c for c in s.get("configurations_curve", [])}
        out.append(row(s["scenario"], "—", derived["none"]))
        for name in ("toes+probes+lock", "toes+probes+lock+pelvis"):
            for source, table in (("derived", derived), ("curve", curve)):
                if name in table:
                    out.append(row("", source, table[name]))
    return "\n".join(out)


def seed_algorithms(report):
    out = ["| scenario | contact | ankle: pen / float | toes: pen / float | toes+probes: pen / float |",
           "|---|---|---|---|---|"]
    for s in report["scenarios"]:
        for source, key in (("derived", "configurations"), ("curve", "configurations_curve")):
            table = {c["name"]: c for c in s.get(key, [])}
            if not table:
                continue
            cells = [f"{pct(table[n]['penetration_frames_ratio'])} / "
                     f"{pct(table[n]['float_frames_ratio'])}"
                     for n in ("ankle", "toes", "toes+probes")]
            out.append(f"| {s['scenario']} | {source} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main():
    report = json.load(open(sys.argv[1]))
    print("### All scenarios\n")
    print(all_scenarios(report))
    print("\n### Ankle, toes, probes\n")
    print(seed_algorithms(report))


if __name__ == "__main__":
    main()
