#!/usr/bin/env python3
"""Markdown tables for docs/study.md from `lucent study` outputs.

usage: scripts/study-table.py NAME=DIR/study.json[@N] ...
       scripts/study-table.py --sweep NAME=DIR/study.json ...

For each study: at resolution N (the paper's; default the largest studied),
8 bits, the four modes and TSM with mean and max error in voxels, bytes, and
the ratios to the paper's configuration (voxel counting, centre endpoints).
With --sweep: lucent's default and the paper's configuration at every
resolution, 8 bits: error as a fraction of the diagonal, bytes, bake time
and the process's peak RSS so far.
"""
import json
import sys


def rows_at(study, n):
    return [r for r in study["rows"] if r["resolution"] == n and r["bits"] == 8]


def sweep(argv):
    print("| scene | N | cells | default error (diag) | paper error (diag) | TSM error (diag) | default bytes | paper bytes |"
          " default bake s | paper bake s | peak RSS MiB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for arg in argv:
        name, path = arg.split("=", 1)
        study = json.load(open(path))
        for n in sorted({r["resolution"] for r in study["rows"]}):
            rows = rows_at(study, n)
            d = next(x for x in rows if x["thickness"] == "exact" and x["endpoints"] == "surface")
            p = next(x for x in rows if x["paper_config"])
            print(f"| {name} | {n} | {d['cells']:,} | {d['lut']['diagonal']['mean']:.5f} | {p['lut']['diagonal']['mean']:.5f} | "
                  f"{p['tsm']['diagonal']['mean']:.5f} | {d['lut_bytes']:,} | {p['lut_bytes']:,} | {d['bake_seconds']:.1f} | "
                  f"{p['bake_seconds']:.1f} | {max(d['peak_rss_mib'], p['peak_rss_mib']):.0f} |")


def main(argv):
    if argv and argv[0] == "--sweep":
        sweep(argv[1:])
        return
    out = []
    for arg in argv:
        name, rest = arg.split("=", 1)
        path, _, res = rest.partition("@")
        study = json.load(open(path))
        n = int(res) if res else max(r["resolution"] for r in study["rows"])
        rows = rows_at(study, n)
        paper = next(r for r in rows if r["paper_config"])
        out.append(f"| {name} ({n}, M = {paper['cells']}) | | | | | | |")
        order = [("exact", "surface", "**lucent default** (exact, surface)"), ("exact", "center", "exact, centre"),
                 ("voxel", "surface", "voxel, surface"), ("voxel", "center", "paper (voxel, centre)")]
        for thickness, endpoints, label in order:
            r = next(x for x in rows if x["thickness"] == thickness and x["endpoints"] == endpoints)
            e, pe = r["lut"]["voxels"]["mean"], paper["lut"]["voxels"]["mean"]
            ratio = f"{e / pe:.2f}" if r is not paper else "1"
            bytes_ratio = f"{r['lut_bytes'] / paper['lut_bytes']:.2f}" if r is not paper else "1"
            if thickness == "exact" and endpoints == "surface":
                ratio, bytes_ratio = f"**{ratio}**", f"**{bytes_ratio}**"
            out.append(f"| | {label} | {e:.3f} | {r['lut']['voxels']['max']:.1f} | {r['lut_bytes']:,} | {ratio} | {bytes_ratio} |")
        out.append(f"| | TSM | {paper['tsm']['voxels']['mean']:.3f} | {paper['tsm']['voxels']['max']:.1f} | | "
                   f"{paper['tsm']['voxels']['mean'] / paper['lut']['voxels']['mean']:.2f} | |")
    print("| scene (N, cells) | configuration | mean error | max error | bytes | x paper error | x paper bytes |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(out))


if __name__ == "__main__":
    main(sys.argv[1:])
