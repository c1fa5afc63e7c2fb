#!/usr/bin/env python3
"""The ceiling of one frame, and the `precision` rule's calibration (issue 8; docs/benchmarks.md,
"The ceiling of one frame"; docs/verdict.md, "`precision` with the cheeks").

Reads `facereg_envelope_study --diagnose` outputs (their "fit pipeline" / "fit truth" lines) and
`facereg_verdict_study` outputs (their "rules failed" column):

  scripts/ceiling.py ceiling ENVELOPE.md...        per envelope row: what fine from the TRUE pose
                                                   gives (the ceiling), what the pipeline registers,
                                                   and the gap by reason
  scripts/ceiling.py ratios ENVELOPE.md... [--verdict STUDY.md...]
                                                   max TRE / precision spread of genuine fits
  scripts/ceiling.py trend ENVELOPE.md...          max TRE / predicted and / precision spread of the
                                                   fits every rule but `precision` passes, by noise,
                                                   distance and occluders (median / 95th / 99th / max)
  scripts/ceiling.py rules ENVELOPE.md... [--verdict STUDY.md...]
                                                   candidate `precision` rules on the fits every
                                                   other rule passes: accepted, < 1.5 mm, >= 2 mm
  scripts/ceiling.py null ENVELOPE.md... [--verdict STUDY.md...]
                                                   the cell chi2 of fits with no misfit (from the truth,
                                                   no occluders) against occluded ones, by noise and
                                                   distance; `precision` re-decided at other nulls
  scripts/ceiling.py outcomes ENVELOPE.md...       per output: registered < 1.5 mm, accepted 1.5-2 mm
                                                   and >= 2 mm, refusals by rule; then every accepted
                                                   fit >= 1.5 mm (row, pose, skin error, rule values)
  scripts/ceiling.py cells ENVELOPE.md... [--verdict STUDY.md...] [--chi2 X,Y,..] [--bias MM,..]
                                                   the cell tests re-decided at other limits (cell_chi2
                                                   at X, biased_cells' floor at MM; "-" = main's) on the
                                                   fits the other rules pass: accepted, < 1.5 mm,
                                                   1.5-2 mm, >= 2 mm; the fits the cells alone refuse
  scripts/ceiling.py skin BEFORE.md... -- AFTER.md...
                                                   the same draws without / with `--skin-error`: by
                                                   deformation RMS and noise, accepted before / after
                                                   and why refused; by offset, the accepted max TRE

Offline: a fit refused by another limit could have been replaced by the surface search's, so the
`rules` table is a guide for choosing; the studies re-run with the chosen limit are the check.
"""
import math
import re
import sys

OCCLUDERS = ["none", "tube", "tube+tape", "tube+tape+drape"]
GOOD, WRONG = 1.5, 2.0


def parse_fit(line):
    """The key=value pairs of one "fit" line."""
    out = {}
    for key, value in re.findall(r"(\w+)=(\S+)", line):
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    out["fails"] = [] if out.get("fails", "-") == "-" else str(out["fails"]).split(",")
    return out


def read_envelope(path):
    """Captures of one envelope output: row (occluders, noise), pipeline fit, truth fit."""
    captures, current = [], None
    for line in open(path):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 13 and cells[0].isdigit():
            occluders = cells[5].split(" ")[0]
            current = {"file": path, "id": int(cells[0]), "row": (occluders, cells[6]), "mm": float(cells[4]), "yaw": float(cells[1]),
                       "pose": f"{cells[1]}/{cells[2]}/{cells[3]} {cells[4]} mm", "occluders": cells[5], "verdict": cells[8],
                       "skin": cells[13] if len(cells) > 13 else "-"}
            captures.append(current)
        elif current and "fit pipeline:" in line:
            current["pipeline"] = parse_fit(line.split("fit pipeline:")[1])
        elif current and "fit truth:" in line:
            current["truth"] = parse_fit(line.split("fit truth:")[1])
    return [c for c in captures if "pipeline" in c and "truth" in c]


def read_verdict(path):
    """Rows of one verdict-study output with a fine transform, as fits (columns found by their header)."""
    fits, col = [], {}
    for line in open(path):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and cells[0] == "change":
            col = {name: k for k, name in enumerate(cells)}
            continue
        if not col or len(cells) < len(col) or "/" not in cells[col["TRE mean / max (mm)"]]:
            continue
        try:
            mean, mx = (float(x) for x in cells[col["TRE mean / max (mm)"]].split("/"))
        except ValueError:
            continue
        pred, misfit = float(cells[col["predicted spread (mm)"]]), float(cells[col["misfit factor"]])
        fails = cells[col["rules failed"]]
        fits.append({
            "change": cells[0], "pose": cells[1], "ok": cells[col["verdict"]] == "ok", "max": mx, "chi2": float(cells[col["cell chi2"]]),
            "jk": float(cells[col["TRE spread (mm)"]]), "pred": pred, "misfit": misfit, "prec": pred * misfit,
            "fails": [] if fails == "-" else fails.split(","),
            "genuine": cells[0] in ("none", "offset +0.5 mm", "offset -0.5 mm"),
            "ratio": float(cells[col["TRE spread (mm)"]]) / pred if pred > 0 else 0.0,
        })
        if "max cell bias (mm)" in col:
            fits[-1]["bias"] = float(cells[col["max cell bias (mm)"]])
    return fits


def has_fine(fit):
    return "max" in fit


def quantile(xs, q):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    k = q * (len(xs) - 1)
    lo = int(math.floor(k))
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


def ceiling(paths):
    rows = {}
    for path in paths:
        for c in read_envelope(path):
            r = rows.setdefault(c["row"], {"n": 0, "ceiling": 0, "oracle_ok": 0, "registered": 0, "gap": {}, "lucky": 0})
            r["n"] += 1
            p, t = c["pipeline"], c["truth"]
            reach = has_fine(t) and t["max"] < GOOD
            got = p["ok"] == 1 and p["max"] < GOOD
            r["ceiling"] += reach
            r["oracle_ok"] += reach and t["ok"] == 1
            r["registered"] += got
            if got and not reach:
                r["lucky"] += 1
            if reach and not got:
                if not has_fine(p):
                    why = "no pose (" + p["stage"] + ")"
                elif p["max"] >= GOOD:
                    why = "fit >= 1.5 mm, " + ("accepted" if p["ok"] == 1 else "refused") + (
                        " (another basin)" if abs(p["max"] - t["max"]) > 0.5 else "")
                else:
                    why = "fit < 1.5 mm refused by " + p["rule"]
                r["gap"][why] = r["gap"].get(why, 0) + 1
    print("| occluders | noise | captures | fine from the truth < 1.5 mm (ceiling) | ... and accepted by the verdict | registered < 1.5 mm | "
          "gap: why | registered, ceiling not |")
    print("|---|---|---|---|---|---|---|---|")
    total = {"n": 0, "ceiling": 0, "oracle_ok": 0, "registered": 0, "lucky": 0}
    gaps = {}
    for occ in OCCLUDERS:
        for noise in ("1x", "2x"):
            r = rows.get((occ, noise))
            if not r:
                continue
            for k in total:
                total[k] += r[k]
            for k, v in r["gap"].items():
                gaps[k] = gaps.get(k, 0) + v
            gap = "; ".join(f"{k} {v}" for k, v in sorted(r["gap"].items(), key=lambda kv: -kv[1])) or "-"
            print(f"| {occ} | {noise} | {r['n']} | {r['ceiling']} | {r['oracle_ok']} | {r['registered']} | {gap} | {r['lucky']} |")
    n = max(1, total["n"])
    print(f"| **all** | | {total['n']} | **{total['ceiling']} ({100 * total['ceiling'] / n:.1f} %)** | "
          f"{total['oracle_ok']} ({100 * total['oracle_ok'] / n:.1f} %) | **{total['registered']} ({100 * total['registered'] / n:.1f} %)** | "
          + "; ".join(f"{k} {v}" for k, v in sorted(gaps.items(), key=lambda kv: -kv[1])) + f" | {total['lucky']} |")


def genuine_fits(envelope_paths, verdict_paths, who="pipeline"):
    """Fits every rule but `precision` passes: (fit, source)."""
    fits = []
    for path in envelope_paths:
        for c in read_envelope(path):
            for key in (["pipeline", "truth"] if who == "both" else [who]):
                f = c[key]
                if has_fine(f) and set(f["fails"]) <= {"precision"}:
                    fits.append((f, "envelope " + key))
    for path in verdict_paths:
        for f in read_verdict(path):
            if set(f["fails"]) <= {"precision"}:
                fits.append((f, "verdict " + ("genuine" if f["genuine"] else "changed")))
    return fits


def split_args(args):
    if "--verdict" in args:
        k = args.index("--verdict")
        return args[:k], args[k + 1:]
    return args, []


def ratios(args):
    env, ver = split_args(args)
    print("| fits | noise | n | max TRE / precision spread: 5th / 50th / 90th / 95th / 99th percentile | max | "
          "max TRE / predicted spread: 50th / 95th |")
    print("|---|---|---|---|---|---|")
    for who in ("pipeline", "truth"):
        fits = [f for f, src in genuine_fits(env, [], who)]
        for name, sel in (("1x", lambda f: f["scale"] < 1.25), ("2x", lambda f: f["scale"] >= 1.25), ("all", lambda f: True)):
            xs = [f["max"] / f["prec"] for f in fits if sel(f) and f["prec"] > 0]
            ys = [f["max"] / f["pred"] for f in fits if sel(f) and f["pred"] > 0]
            print(f"| envelope {who} | {name} | {len(xs)} | " + " / ".join(f"{quantile(xs, q):.2f}" for q in (0.05, 0.5, 0.9, 0.95, 0.99))
                  + f" | {max(xs) if xs else float('nan'):.2f} | " + " / ".join(f"{quantile(ys, q):.2f}" for q in (0.5, 0.95)) + " |")
    # The study's 1x genuine rows are mostly its +-0.5 mm offsets, a bias no spread speaks of: 2x rows only.
    vfits = [f for f, src in genuine_fits([], ver) if src == "verdict genuine" and "noise 2x" in f["pose"]]
    xs = [f["max"] / f["prec"] for f in vfits if f["prec"] > 0]
    print(f"| verdict study genuine | 2x | {len(xs)} | " + " / ".join(f"{quantile(xs, q):.2f}" for q in (0.05, 0.5, 0.9, 0.95, 0.99))
          + f" | {max(xs) if xs else float('nan'):.2f} | |")


def trend(paths):
    """Is the predicted spread calibrated? A calibrated one gives a ratio that depends on neither."""
    caps = [c for p in paths for c in read_envelope(p)]

    def q(xs):
        if not xs:
            return "-"
        return " / ".join(f"{quantile(xs, x):.2f}" for x in (0.5, 0.95, 0.99)) + f" / {max(xs):.2f}"

    groups = [("all", lambda c, f: True)]
    groups += [(n, (lambda n: lambda c, f: c["row"][1] == n)(n)) for n in ("1x", "2x")]
    for noise in ("", "2x "):
        groups += [(f"{noise}{lo}-{lo + 100} mm", (lambda noise, lo: lambda c, f: (not noise or c["row"][1] == "2x")
                                                   and lo <= f["z"] < lo + 100)(noise, lo)) for lo in (400, 500, 600, 700)]
    groups += [(o, (lambda o: lambda c, f: c["row"][0] == o)(o)) for o in OCCLUDERS]
    for who in ("pipeline", "truth"):
        fits = [(c, c[who]) for c in caps if has_fine(c[who]) and set(c[who]["fails"]) <= {"precision"}]
        print(f"\n{who} fits every rule but `precision` passes: {len(fits)}\n")
        print("| fits | n | max TRE / predicted spread: 50th / 95th / 99th / max | max TRE / precision spread: 50th / 95th / 99th / max |")
        print("|---|---|---|---|")
        for name, sel in groups:
            sub = [f for c, f in fits if sel(c, f)]
            print(f"| {name} | {len(sub)} | {q([f['max'] / f['pred'] for f in sub if f['pred'] > 0])} | "
                  f"{q([f['max'] / f['prec'] for f in sub if f['prec'] > 0])} |")


def rules(args):
    env, ver = split_args(args)
    fits = genuine_fits(env, ver)
    # Candidate forms of `precision`: the misfit factor's weight k (spread x misfit^k), the limit.
    forms = []
    for k in (0.0, 1.0, 1.5, 2.0):
        for limit in (0.55, 0.6, 0.65, 0.7, 0.75, 0.8):
            forms.append((f"pred x misfit^{k:g} <= {limit:.2f}", lambda f, k=k, limit=limit: f["pred"] * f["misfit"] ** k <= limit))
    print("| rule | envelope accepted | < 1.5 mm | 1.5-2 mm | >= 2 mm | worst | verdict study accepted | its >= 2 mm | its worst |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, rule in forms:
        print(rule_row(name, fits, rule, verdict_middle=False))


def rule_row(name, fits, accepts, verdict_middle):
    """One table row of a candidate rule over the genuine fits: what the envelope and the verdict
    study would accept under it, how many of those are good (< 1.5 mm), in between and wrong."""
    e = [f for f, src in fits if src.startswith("envelope") and accepts(f)]
    v = [f for f, src in fits if src.startswith("verdict") and accepts(f)]
    middle = f"{sum(GOOD <= f['max'] < WRONG for f in v)} | " if verdict_middle else ""
    return (f"| {name} | {len(e)} | {sum(f['max'] < GOOD for f in e)} | {sum(GOOD <= f['max'] < WRONG for f in e)} | "
            f"{sum(f['max'] >= WRONG for f in e)} | {max([f['max'] for f in e], default=0):.2f} | {len(v)} | {middle}"
            f"{sum(f['max'] >= WRONG for f in v)} | {max([f['max'] for f in v], default=0):.2f} |")


def null(args):
    """The misfit factor's null: what the cell chi2 reads where nothing but noise is left."""
    env, ver = split_args(args)
    caps = [c for p in env for c in read_envelope(p)]

    def q(xs):
        if not xs:
            return "- | -"
        return f"{sum(xs) / len(xs):.2f} | " + " / ".join(f"{quantile(xs, x):.2f}" for x in (0.05, 0.5, 0.9, 0.95))

    groups = [("all", lambda c: True)]
    groups += [(n, (lambda n: lambda c: c["row"][1] == n)(n)) for n in ("1x", "2x")]
    for noise in ("1x", "2x"):
        groups += [(f"{noise} {lo}-{lo + 100} mm", (lambda noise, lo: lambda c: c["row"][1] == noise and lo <= c["mm"] < lo + 100)(noise, lo))
                   for lo in (400, 500, 600)]
    # Where the factor can decide: predicted spread x sqrt(max_cell_chi2 1.6 / null 0.6) > 2/3 mm.
    groups += [("predicted >= 0.41 mm", lambda c: c["truth"].get("pred", 0) >= 0.41)]
    groups += [(f"yaw {'< 30' if lo == 0 else '>= 30'} deg", (lambda lo: lambda c: (abs(c["yaw"]) >= 30) == (lo == 30))(lo)) for lo in (0, 30)]
    print("| fits (max TRE < 1.5 mm) | occluders | n | cell chi2 mean | 5th / 50th / 90th / 95th |")
    print("|---|---|---|---|---|")
    for who in ("truth", "pipeline"):
        for occ in ("none", "occluded"):
            for name, sel in groups:
                xs = [c[who]["chi2"] for c in caps if sel(c) and (c["row"][0] == "none") == (occ == "none") and has_fine(c[who])
                      and c[who]["max"] < GOOD]
                print(f"| {who}, {name} | {occ} | {len(xs)} | {q(xs)} |")
    vf = [f for path in ver for f in read_verdict(path) if f["genuine"] and f["max"] < GOOD]
    for noise in ("1x", "2x"):
        xs = [f["chi2"] for f in vf if ("noise 2x" in f["pose"]) == (noise == "2x")]
        print(f"| verdict study genuine, {noise} | (as the study) | {len(xs)} | {q(xs)} |")
    # Offline: `precision` at other nulls on the fits every other rule passes (the pipeline's).
    fits = genuine_fits(env, ver)
    print("\n| null | envelope accepted | < 1.5 mm | 1.5-2 mm | >= 2 mm | worst | verdict study accepted | its 1.5-2 mm | its >= 2 mm | its worst |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n0 in (0.6, 0.7, 0.75, 0.8, 0.9, 1.0):
        def passes(f, n0=n0):
            return f["pred"] * math.sqrt(max(1.0, f["chi2"] / n0)) <= 2.0 / 3.0
        print(rule_row(f"{n0:.2f}", fits, passes, verdict_middle=True))


def outcomes(paths):
    # The envelope's headline counts side by side (e.g. without and with --skin-error), with the
    # refusals by rule (or refusing stage), and the accepted fits that are not good: the ones a
    # change of the simulated world could make wrong.
    print("| output | captures | registered | < 1.5 mm | accepted 1.5-2 mm | accepted >= 2 mm | refused: by rule |")
    print("|---|---|---|---|---|---|---|")
    bad = []
    for path in paths:
        caps = read_envelope(path)
        ok = [c for c in caps if c["pipeline"]["ok"] == 1]
        refused = {}
        for c in caps:
            if c["pipeline"]["ok"] != 1:
                why = c["verdict"][len("refused ("):-1] if c["verdict"].startswith("refused (") else c["verdict"]
                refused[why] = refused.get(why, 0) + 1
        good = sum(c["pipeline"]["max"] < GOOD for c in ok)
        mid = [c for c in ok if GOOD <= c["pipeline"]["max"] < WRONG]
        wrong = [c for c in ok if c["pipeline"]["max"] >= WRONG]
        bad += mid + wrong
        by_rule = ", ".join(f"{k} {v}" for k, v in sorted(refused.items(), key=lambda kv: (-kv[1], kv[0])))
        print(f"| {path} | {len(caps)} | {len(ok)} | {good} | {len(mid)} | {len(wrong)} | {sum(refused.values())}: {by_rule} |")
    if bad:
        print("\n| output | # | pose (yaw/pitch/roll, distance) | occluders | noise | skin error (mm) | path | max TRE | pred | misfit | prec | "
              "chi2 | jk | ratio | truth fit max |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for c in bad:
            p, t = c["pipeline"], c["truth"]
            print(f"| {c['file']} | {c['id']} | {c['pose']} | {c['occluders']} | {c['row'][1]} | {c['skin']} | {p['path']} | {p['max']:.3f} | "
                  f"{p['pred']:.3f} | {p['misfit']:.3f} | {p['prec']:.3f} | {p['chi2']:.3f} | {p['jk']:.3f} | {p['ratio']:.3f} | "
                  f"{t['max'] if has_fine(t) else float('nan'):.3f} |")


def skin(args):
    # What --skin-error does to the same captures (same seeds: same poses, occluders, noise): the
    # verdict sees the deformation (a misfit), not the offset (it moves the pose, TRE grows).
    cut = args.index("--")
    before = {(k, c["id"]): c for k, path in enumerate(args[:cut]) for c in read_envelope(path)}
    after = {(k, c["id"]): c for k, path in enumerate(args[cut + 1:]) for c in read_envelope(path)}

    def drawn(c):
        offset, rest = c["skin"].split("/")
        rms, wavelength = rest.split("@")
        return float(offset), float(rms), float(wavelength)

    bins = {}
    for key, c in after.items():
        offset, rms, _ = drawn(c)
        b = bins.setdefault((min(2, int(rms / 0.1)), c["row"][1]), {"n": 0, "before": 0, "after": 0, "lost": {}, "lost_good": 0})
        p, q = before[key]["pipeline"], c["pipeline"]
        b["n"] += 1
        b["before"] += p["ok"] == 1
        b["after"] += q["ok"] == 1
        if p["ok"] == 1 and q["ok"] != 1:
            why = q["rule"] if q["rule"] != "-" else q["stage"]
            b["lost"][why] = b["lost"].get(why, 0) + 1
            b["lost_good"] += has_fine(q) and q["max"] < GOOD
    print("| deformation RMS (mm) | noise | captures | accepted without | accepted with | lost: refused by | lost with a fit < 1.5 mm |")
    print("|---|---|---|---|---|---|---|")
    for (r, noise), b in sorted(bins.items()):
        lost = ", ".join(f"{k} {v}" for k, v in sorted(b["lost"].items(), key=lambda kv: (-kv[1], kv[0]))) or "-"
        print(f"| {0.1 * r:.1f}-{0.1 * r + 0.1:.1f} | {noise} | {b['n']} | {b['before']} | {b['after']} | {lost} | {b['lost_good']} |")
    print("\n| offset (mm) | accepted | max TRE median / 95th / max (mm) | mean TRE median | max TRE / precision spread median / max |")
    print("|---|---|---|---|---|")
    ok = [c["pipeline"] for c in before.values() if c["pipeline"]["ok"] == 1]
    rows = [("none (without)", ok)]
    # The row prints the offset to 0.01 mm: half-open bins, the last one closed.
    for lo, hi in ((0, 0.15), (0.15, 0.3), (0.3, 0.4), (0.4, 0.5)):
        fits = [c["pipeline"] for c in after.values() if c["pipeline"]["ok"] == 1 and lo <= abs(drawn(c)[0]) < (hi if hi < 0.5 else 1)]
        rows.append((f"{lo:.2f}-{hi:.2f}", fits))
    for label, fits in rows:
        mx, ratio = [f["max"] for f in fits], [f["max"] / f["prec"] for f in fits]
        print(f"| {label} | {len(fits)} | {quantile(mx, 0.5):.2f} / {quantile(mx, 0.95):.2f} / {max(mx, default=0):.2f} | "
              f"{quantile([f['mean'] for f in fits], 0.5):.2f} | {quantile(ratio, 0.5):.2f} / {max(ratio, default=0):.2f} |")


def cells(args):
    # What the cell tests alone refuse, and what other limits would accept: a fit passes when every
    # rule but the cells passes and its cell chi2 / worst cell bias are under the limits tried. The
    # misfit factor (precision) keeps its chi2: precision is among the other rules as printed.
    # Offline: a fit the cells refused may have been replaced by the search's (see `rules`).
    def option(name, default):
        if name not in args:
            return default
        k = args.index(name)
        value = args[k + 1]
        del args[k:k + 2]
        return [None if v == "-" else float(v) for v in value.split(",")]

    chi2_limits = option("--chi2", [None])
    bias_floors = option("--bias", [None])
    envelope, verdict = split_args(args)
    fits = [dict(c["pipeline"], source=f"{c['file']}#{c['id']}", skin=c["skin"], row=c["row"]) for p in envelope
            for c in read_envelope(p) if has_fine(c["pipeline"])]
    fits += [dict(f, source=f"{p}: {f['change']}, {f['pose']}", skin=f["change"], row=("-", "-")) for p in verdict for f in read_verdict(p)]
    cell_rules = {"cell_chi2", "biased_cells"}
    only_cells = [f for f in fits if f["fails"] and set(f["fails"]) <= cell_rules]
    print(f"{len(fits)} fits; {sum(not f['fails'] for f in fits)} pass every rule; {len(only_cells)} refused by the cells alone\n")
    print("| cell_chi2 limit | biased_cells floor (mm) | accepted | < 1.5 mm | 1.5-2 mm | >= 2 mm | worst (mm) | gained | gained >= 2 mm |")
    print("|---|---|---|---|---|---|---|---|---|")
    for x in chi2_limits:
        for y in bias_floors:
            def passes(f):
                rest = set(f["fails"]) - cell_rules
                chi2_ok = "cell_chi2" not in f["fails"] if x is None else f["chi2"] <= x
                if y is None:
                    bias_ok = "biased_cells" not in f["fails"]
                else:
                    bias_ok = "biased_cells" not in f["fails"] or ("bias" in f and f["bias"] <= y)
                return not rest and chi2_ok and bias_ok
            ok = [f for f in fits if passes(f)]
            gained = [f for f in ok if f["fails"]]
            mx = [f["max"] for f in ok]
            print(f"| {'main' if x is None else x} | {'main' if y is None else y} | {len(ok)} | {sum(m < GOOD for m in mx)} | "
                  f"{sum(GOOD <= m < WRONG for m in mx)} | {sum(m >= WRONG for m in mx)} | {max(mx, default=0):.2f} | {len(gained)} | "
                  f"{sum(f['max'] >= WRONG for f in gained)} |")
    print("\n| fit | skin / change | fails | max TRE | chi2 | max cell bias | pred | prec | max / prec | jk ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for f in sorted(only_cells, key=lambda f: -f["max"]):
        print(f"| {f['source']} | {f['skin']} | {','.join(f['fails'])} | {f['max']:.2f} | {f['chi2']:.2f} | {f.get('bias', float('nan')):.2f} | "
              f"{f['pred']:.3f} | {f['prec']:.3f} | {f['max'] / f['prec']:.2f} | {f.get('ratio', float('nan')):.2f} |")


if __name__ == "__main__":
    commands = {"ceiling": lambda a: ceiling(a), "ratios": ratios, "trend": trend, "rules": rules, "null": null, "outcomes": outcomes, "skin": skin,
                "cells": cells}
    if len(sys.argv) < 3 or sys.argv[1] not in commands:
        sys.exit(__doc__)
    commands[sys.argv[1]](sys.argv[2:])
