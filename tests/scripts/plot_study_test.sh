#!/usr/bin/env bash
# scripts/plot_study.py on reduced studies, checked through its --manifest (the labels,
# titles and legends read back from the matplotlib objects): no empty label, no raw YAML
# key (a.b_c, an_underscore_key, key[0]), a unit in brackets on every axis whose quantity
# has one, no text outside the figure, a legend on every figure but the 3D views, error
# bars on the Monte-Carlo figures, no duplicate figure (same title + labels + data file,
# or all of its plotted data inside another figure), the cross-run comparison of a study
# of the test's own (three platforms on one plot), and the one-gyro curve of the Allan
# figure. A sweep over a key the label table lacks is reported on stderr and fails the
# checks (the checker is tested too).
#   plot_study_test.sh GYROARRAY PYTHON SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 py=$2 src=$3 work=$4
rm -rf "$work" && mkdir -p "$work/fig"
for s in table3 table3_mc planar_pair three_gyro_sine ma_window fault_tolerant anisotropic_triads chang_axial; do
  "$bin" run "$src/studies/$s.yaml" --reduced --out-dir "$work" --quiet > "$work/run_$s.txt"
done
# The comparison across runs of one study: single-axis gyros on the first N faces of three
# platforms, one line per platform.
cat > "$work/platforms.yaml" <<'EOF'
study: platforms
description: "Single-axis gyros on the first N faces of three platforms"
runs:
  - kind: analytic
    name: icosahedron
    array: {platform: icosahedron, sensor: single-axis, count: 3, sigma_dps: 0.04}
    sweep: {array.count: {from: 3, to: 6, step: 1}}
  - kind: analytic
    name: dodecahedron
    array: {platform: dodecahedron, sensor: single-axis, count: 3, sigma_dps: 0.04}
    sweep: {array.count: {from: 3, to: 6, step: 1}}
  - kind: analytic
    name: truncated_icosahedron
    array: {platform: truncated_icosahedron, sensor: single-axis, count: 3, sigma_dps: 0.04}
    sweep: {array.count: {from: 3, to: 6, step: 1}}
EOF
# A sweep over a key without words in plot_study.py's LABELS table (trials_per_chunk: a
# reduction setting nobody plots against): the checker must refuse its figure.
cat > "$work/unknown.yaml" <<'EOF'
study: unknown_key
runs:
  - kind: monte_carlo
    name: chunks
    array: {platform: icosahedron, faces: table2, count: 2, sigma_dps: 0.04}
    rate_hz: 10
    duration_s: 20
    trials: 4
    sweep: {trials_per_chunk: [1, 2]}
EOF
"$bin" run "$work/platforms.yaml" --out-dir "$work" --quiet > "$work/run_platforms.txt"
"$bin" run "$work/unknown.yaml" --out-dir "$work" --quiet > "$work/run_unknown.txt"

plot() {  # plot NAME H5...: plot_study.py with a manifest per call
  local name=$1; shift
  "$py" "$src/scripts/plot_study.py" "$@" --out "$work/fig" --manifest "$work/manifest_$name.json" \
    > "$work/plot_$name.txt" 2> "$work/plot_$name.err" || { cat "$work/plot_$name.err" >&2; echo "FAIL: plot_study.py $*" >&2; exit 1; }
}
plot table3 "$work/table3.h5" "$work/table3_mc.h5"
for s in planar_pair three_gyro_sine ma_window fault_tolerant anisotropic_triads chang_axial platforms; do
  plot "$s" "$work/$s.h5"
done
"$py" "$src/scripts/plot_study.py" "$work/unknown_key.h5" --out "$work/fig_unknown" \
  --manifest "$work/manifest_unknown.json" > "$work/plot_unknown.txt" 2> "$work/plot_unknown.err"
grep -q "no words for the swept key 'trials_per_chunk'" "$work/plot_unknown.err" \
  || { echo "FAIL: an unknown swept key is not reported on stderr" >&2; exit 1; }

cat > "$work/check.py" <<'PY'
import json, re, sys

RAW = [(re.compile(r"\b[A-Za-z]\w*\.[A-Za-z]\w*"), "a dot-separated YAML key"),
       (re.compile(r"\w_\w"), "an underscore-joined key"),
       (re.compile(r"\w\[\d+\]"), "an indexed YAML key")]
# An axis label naming one of these quantities needs its unit in brackets.
UNIT_WORDS = re.compile(r"\b(sigma|deviation|error|trace|PI|tau|time|window|walk|bias|elevation|azimuth|"
                        r"angle|rate|bandwidth|step|density|frequency|noise)\b", re.I)


def check(entries):
    errors, seen, series = [], {}, []
    for e in entries:
        f = e["file"].rsplit("/", 1)[-1]
        with open(e["file"], "rb") as fh:
            if fh.read(8) != b"\x89PNG\r\n\x1a\n":
                errors.append(f"{f}: not a PNG file")
        if not e["title"].strip():
            errors.append(f"{f}: empty title")
        if not e["xlabel"].strip() or not e["ylabel"].strip():
            errors.append(f"{f}: empty x or y label")
        texts = [("title", e["title"])] + [("legend", t) for t in e["legend"]]
        for a in e["axes"]:
            labels = [("y label", a["ylabel"])]
            if a["role"] in ("main", "panel") and (a["role"] == "panel" or not any(
                    b["role"] == "panel" for b in e["axes"])):
                labels.append(("x label", a["xlabel"]))
            if "zlabel" in a:
                labels.append(("z label", a["zlabel"]))
            for what, text in labels:
                if not text.strip():
                    errors.append(f"{f}: {a['role']} axes: empty {what}")
                elif UNIT_WORDS.search(text) and not re.search(r"\[[^\]]+\]", text):
                    errors.append(f"{f}: {what} '{text}' names a quantity with a unit but has none in brackets")
            texts += labels + [("panel title", a["title"])]
        for what, text in texts:
            for rx, name in RAW:
                m = rx.search(text)
                if m:
                    errors.append(f"{f}: {what} '{text}' holds {name} ('{m.group(0)}'): raw YAML key")
        if not e["legend"] and "_geometry_" not in f:
            errors.append(f"{f}: no legend")
        if any(not t.strip() for t in e["legend"]):
            errors.append(f"{f}: an empty legend entry")
        if e["clipped"]:
            errors.append(f"{f}: text outside the figure (clipped): {e['clipped']}")
        key = (e["title"], e["xlabel"], e["ylabel"], tuple(e["data"]))
        if key in seen:
            errors.append(f"{f}: duplicate of {seen[key]} (same title, labels and data file)")
        seen[key] = f
        series.append((f, set(e["series"])))
    for f, s in series:
        for g, t in series:
            if f != g and s and s <= t:
                errors.append(f"{f}: every plotted series is also in {g} (duplicate figure)")
    return errors


def by_file(entries):
    return {e["file"].rsplit("/", 1)[-1]: e for e in entries}


mode, paths = sys.argv[1], sys.argv[2:]
entries = [e for p in paths for e in json.load(open(p))]
errors = check(entries)
if mode == "refuse":   # the checker itself: the figure of the unlabelled key must fail
    if not any("raw YAML key" in x for x in errors):
        sys.exit("FAIL: the checker accepts a figure labelled with a raw YAML key")
    sys.exit(0)
figs = by_file(entries)
expect = {
    "table3_and_table3_mc_sigma_vs_n.png": "the combined 1-sigma against N of table3 and table3_mc",
    "planar_pair_pi_surface_pi_grid.png": "the PI surface",
    "planar_pair_histogram_*_bad_pair_80_45_mc.png": "a histogram (the run index depends on --reduced)",
    "three_gyro_sine_allan_0001_sine_maneuver.png": "the Allan figure",
    "ma_window_sweep_window_vs_walk.png": "the window-against-walk sweep",
    "fault_tolerant_optimum_fault_1.png": "the fault-tolerant optimum against the best cone",
    "fault_tolerant_geometry_fault_1.png": "one geometry figure for all N of fault_tolerant",
    "anisotropic_triads_trace_vs_n.png": "the comparison of the anisotropic_triads runs",
    "platforms_trace_vs_n.png": "the comparison of the three platforms",
    "chang_axial_sweep_filter.png": "the filter's noise against bandwidth",
    "chang_axial_datasheet_0003_filter.png": "a data sheet",
}
for f, what in expect.items():
    if not any(re.fullmatch(re.escape(f).replace(r"\*", r"\d+"), g) for g in figs):
        errors.append(f"{f} missing ({what})")
for f in ("table3_sigma_vs_n.png", "table3_mc_sigma_vs_n.png", "table3_mc_sweep_test_bed.png",
          "fault_tolerant_geometry_0000_fault_1.png", "anisotropic_triads_optimum_free_triads.png"):
    if f in figs:
        errors.append(f"{f} written: its data are in another figure")
if not errors:
    e = figs["ma_window_sweep_window_vs_walk.png"]
    if e["xlabel"] != "moving-average window [samples]":
        errors.append(f"ma_window: x label '{e['xlabel']}'")
    if not any(t.startswith("bias walk K = ") and t.endswith(" deg/s/sqrt(s)") for t in e["legend"]):
        errors.append(f"ma_window: no 'bias walk K = ... deg/s/sqrt(s)' legend entry: {e['legend']}")
    for f in ("ma_window_sweep_window_vs_walk.png", "table3_and_table3_mc_sigma_vs_n.png",
              "chang_axial_sweep_filter.png"):
        if figs[f]["errorbars"] < 1 or not any("95 % interval" in t for t in figs[f]["legend"]):
            errors.append(f"{f}: Monte-Carlo points without their 95 % interval as error bars")
    if not figs["table3_and_table3_mc_sigma_vs_n.png"]["xlabel"].startswith("number of gyros"):
        errors.append("sigma_vs_n: x label is not the number of gyros")
    legend = figs["platforms_trace_vs_n.png"]["legend"]
    for p in ("icosahedron", "dodecahedron", "truncated icosahedron"):
        if not any(t.startswith(p + ":") for t in legend):
            errors.append(f"platforms comparison: no line for {p}: {legend}")
    if not any(t.startswith("one gyro") for t in figs["three_gyro_sine_allan_0001_sine_maneuver.png"]["legend"]):
        errors.append("Allan figure: no one-gyro curve beside the array")
    if not any(t.startswith("one gyro") for t in figs["chang_axial_datasheet_0003_filter.png"]["legend"]):
        errors.append("data sheet: no one-gyro curve beside the array")
if errors:
    print("\n".join("FAIL: " + x for x in errors), file=sys.stderr)
    sys.exit(1)
print(f"{len(entries)} figures checked")
PY
"$py" "$work/check.py" accept "$work"/manifest_{table3,planar_pair,three_gyro_sine,ma_window,fault_tolerant,anisotropic_triads,chang_axial,platforms}.json
"$py" "$work/check.py" refuse "$work/manifest_unknown.json"
echo "PASS"
