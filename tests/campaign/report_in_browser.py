#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""A campaign's report as the people who read it see it: in a browser, as a CI summary, in pandas.

Usage: report_in_browser.py HEHPA_EMU ARTIFACT_DIR

Runs a small campaign with a category axis (the controller) and plots, then checks with readers no
one here wrote:
- headless Chromium (Debian's `chromium`) loads report.html from a folder of its own (nothing beside
  it): the verdict table, the per-category table and a row per run render, and every image is
  decoded (naturalWidth > 0: no broken image); its screenshot is kept in ARTIFACT_DIR;
- report.md has the verdict and category tables;
- pandas reads results.jsonl with numeric columns for the number axes, in SI.
Exit 0 when every check holds; otherwise each failed check is printed and the exit is 1.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

SPEC = """
name: browser-check
faults:
  - {kind: disturbance, shape: trapezoid, start: 40 ms, duration: 20 ms, rise: 4 ms, amplitude: 300 N}
vary:
  axes:
    - {path: "faults[0].amplitude", values: [100 N, 700 N]}
    - {path: "faults[0].duration", values: [10 ms, 20 ms]}
    - {path: controller, values: [ftsmc, smc]}
acceptance:
  settle_after: 20 ms
  a_error_max: 0.2 m/s^2
"""

# Run in the page after it loads: what rendered, written into the DOM that --dump-dom prints.
PROBE = """
<script>
window.addEventListener('load', () => {
  const images = Array.from(document.images);
  const result = {
    images: images.length,
    decoded: images.filter(i => i.complete && i.naturalWidth > 0).length,
    verdict_rows: document.querySelectorAll('#verdicts tr').length,
    category_rows: document.querySelectorAll('#by-category tr').length,
    run_rows: document.querySelectorAll('#runs tr').length,
    external: Array.from(document.querySelectorAll('[src],[href]'))
        .map(e => e.getAttribute('src') || e.getAttribute('href'))
        .filter(u => !u.startsWith('data:') && !u.startsWith('#')).length,
  };
  const pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = 'PROBE' + JSON.stringify(result) + 'PROBE';
  document.body.appendChild(pre);
});
</script>
"""


def chromium(*args):
    command = ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
               "--no-first-run", "--disable-extensions", "--allow-file-access-from-files",
               "--virtual-time-budget=10000", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "HOME": tempfile.mkdtemp(prefix="hehpa-chromium-home-")})


def main():
    emu, artifacts = sys.argv[1], sys.argv[2]
    os.makedirs(artifacts, exist_ok=True)
    problems = []
    with tempfile.TemporaryDirectory(prefix="hehpa-report-") as work:
        spec = os.path.join(work, "spec.yaml")
        with open(spec, "w") as f:
            f.write(SPEC)
        out = os.path.join(work, "out")
        run = subprocess.run([emu, "campaign", spec, "--out", out, "--jobs", "2"], capture_output=True, text=True,
                             timeout=300)
        if run.returncode not in (0, 6):
            print(f"campaign exited {run.returncode}: {run.stderr}")
            return 1

        # The HTML alone in a folder of its own: a CI artifact is kept so, without the PNGs beside it.
        alone = os.path.join(work, "alone")
        os.makedirs(alone)
        with open(os.path.join(out, "report.html")) as f:
            html = f.read()
        shutil.copy(os.path.join(out, "report.html"), os.path.join(alone, "report.html"))
        with open(os.path.join(alone, "probed.html"), "w") as f:
            f.write(html.replace("</body>", PROBE + "</body>"))

        dom = chromium("--dump-dom", "file://" + os.path.join(alone, "probed.html"))
        found = re.search(r"PROBE(\{.*?\})PROBE", dom.stdout)
        if not found:
            problems.append(f"chromium printed no probe result (exit {dom.returncode}): {dom.stderr[-800:]}")
        else:
            probe = json.loads(found.group(1))
            print("chromium:", probe)
            if probe["images"] != 2:
                problems.append(f"{probe['images']} images, expected verdicts.png and worst-runs.png")
            if probe["decoded"] != probe["images"]:
                problems.append(f"only {probe['decoded']} of {probe['images']} images decoded (a broken image)")
            if probe["verdict_rows"] < 2:
                problems.append("the verdict table has no row")
            if probe["category_rows"] != 3:
                problems.append(f"the per-category table has {probe['category_rows'] - 1} rows, expected ftsmc and smc")
            if probe["run_rows"] != 9:
                problems.append(f"the runs table has {probe['run_rows'] - 1} rows, expected 8")
            if probe["external"] != 0:
                problems.append(f"{probe['external']} references to files beside the page: not one file")

        screenshot = os.path.join(artifacts, "report.png")
        if os.path.exists(screenshot):
            os.remove(screenshot)
        shot = chromium("--window-size=1300,2400", "--screenshot=" + screenshot,
                        "file://" + os.path.join(alone, "report.html"))
        if not os.path.exists(screenshot) or os.path.getsize(screenshot) < 20000:
            problems.append(f"no screenshot, or a blank one (exit {shot.returncode}): {shot.stderr[-500:]}")
        else:
            import matplotlib.image  # Debian's python3-matplotlib, as the plots
            pixels = matplotlib.image.imread(screenshot)
            colours = len({tuple(p) for p in pixels[::16, ::16].reshape(-1, pixels.shape[2]).tolist()})
            print(f"screenshot: {screenshot}, {os.path.getsize(screenshot)} bytes, {colours} colours sampled")
            if colours < 20:
                problems.append(f"the screenshot has {colours} colours: the plots did not render")

        with open(os.path.join(out, "report.md")) as f:
            md = f.read()
        for expected in ("| verdict | runs |", "| controller | ftsmc |", "| controller | smc |", "## Worst runs"):
            if expected not in md:
                problems.append(f"report.md lacks '{expected}'")
        shutil.copy(os.path.join(out, "report.md"), os.path.join(artifacts, "report.md"))
        shutil.copy(os.path.join(out, "report.html"), os.path.join(artifacts, "report.html"))

        import pandas  # Debian's python3-pandas
        frame = pandas.read_json(os.path.join(out, "results.jsonl"), lines=True)
        values = pandas.json_normalize(frame["values"])
        for column, expected in (("faults[0].amplitude", {100.0, 700.0}), ("faults[0].duration", {0.01, 0.02})):
            if not pandas.api.types.is_numeric_dtype(values[column]):
                problems.append(f"pandas reads {column} as {values[column].dtype}, not numbers")
            elif set(values[column].round(9)) != expected:
                problems.append(f"{column} holds {sorted(set(values[column]))}, expected {sorted(expected)} in SI")
        if set(values["controller"]) != {"ftsmc", "smc"}:
            problems.append(f"controller holds {set(values['controller'])}")
        with open(os.path.join(out, "campaign.json")) as f:
            axes = {a["path"]: a for a in json.load(f)["axes"]}
        if axes["faults[0].amplitude"].get("unit") != "N" or axes["faults[0].duration"].get("unit") != "s":
            problems.append(f"campaign.json's axes have the wrong units: {axes}")
        if axes["controller"].get("kind") != "category":
            problems.append("campaign.json does not call the controller axis a category")
    for p in problems:
        print("FAILED:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
