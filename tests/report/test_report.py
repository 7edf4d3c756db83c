"""`ddsrl report` on real run folders of `ddsrl train`: the page's plotted points are the values
in the runs' CSV files, each figure's PNG shows its lines where the page draws them, seeds are
drawn as a median with a range, and the page passes its own check in a real browser.

  test_points_are_the_csv_values   every drawn point of every run series, turned back through
                                   the plot's axes, is the CSV row it stands for
  test_png_export                  the PNGs decode, have the page's size, and show each line's
                                   colour at its points
  test_seeds_median_and_range      two seeds of one config: a median line and a shaded range
  test_bad_run_folders             a folder that is not a run, a broken CSV: named, exit 1 / 64
  test_in_headless_chromium        Chromium loads the page offline, logs no console message, the
                                   page's self-check says ok, and a screenshot is taken (skipped
                                   only when no chromium binary is installed)

By hand: /usr/bin/python3 -m pytest tests/report --ddsrl build/ddsrl
"""
import csv
import html.parser
import json
import math
import os
import shutil
import struct
import subprocess
import zlib

import pytest

pytestmark = pytest.mark.timeout(240)


def train(ddsrl, folder, preset, seed, *extra):
    r = subprocess.run([ddsrl, "--log-level", "warning", "train", preset, "--seed", str(seed), "--run-dir",
                        str(folder), "--json", *extra], capture_output=True, text=True, timeout=200)
    assert r.returncode == 0, r.stderr
    return folder


@pytest.fixture(scope="module")
def runs(ddsrl, tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    return {
        "ppo1": train(ddsrl, base / "ppo-seed1", "cartpole_ppo", 1, "--set", "stop.env_steps=30000"),
        "ppo2": train(ddsrl, base / "ppo-seed2", "cartpole_ppo", 2, "--set", "stop.env_steps=30000"),
        "dqn": train(ddsrl, base / "dqn", "cartpole_dqn", 1, "--set", "stop.env_steps=6000", "--set",
                     "eval.every=2000", "--set", "eval.episodes=3"),
    }


def report(ddsrl, out, folders, *extra):
    r = subprocess.run([ddsrl, "report", *map(str, folders), "-o", str(out), "--json", *extra], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


class Figures(html.parser.HTMLParser):
    """The figures of a report page: per svg id its plot box and axes, and its series with their points."""

    def __init__(self):
        super().__init__()
        self.figures, self.fig, self.series, self.selfcheck = {}, None, None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "svg" and "figure" in a.get("class", ""):
            self.fig = {"plot": None, "series": []}
            self.figures[a["id"][4:]] = self.fig
        elif tag == "g" and a.get("class") == "plot":
            self.fig["plot"] = {k[5:]: float(v) for k, v in a.items() if k.startswith("data-")}
        elif tag == "g" and a.get("class") == "series":
            self.series = {"kind": a["data-kind"], "run": a["data-run"], "label": a["data-label"],
                           "points": int(a["data-points"]), "stroke": a["stroke"], "xy": []}
            self.fig["series"].append(self.series)
        elif tag == "polyline" and self.series is not None:
            for p in a["points"].split():
                x, y = p.split(",")
                self.series["xy"].append((float(x), float(y)))
        elif tag == "div" and a.get("id") == "selfcheck":
            self.selfcheck = a

    def handle_endtag(self, tag):
        if tag == "g" and self.series is not None:
            self.series = None


def parse(path):
    p = Figures()
    with open(path) as f:
        p.feed(f.read())
    return p


def data_of(plot, px, py):
    x = plot["x-lo"] + (px - plot["left"]) / (plot["right"] - plot["left"]) * (plot["x-hi"] - plot["x-lo"])
    y = plot["y-lo"] + (plot["bottom"] - py) / (plot["bottom"] - plot["top"]) * (plot["y-hi"] - plot["y-lo"])
    return x, y


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def number(cell):
    return float(cell) if cell not in ("", None) else math.nan


# figure id -> (file, x column, y column, or the learner metric's name)
COLUMNS = {
    "return_steps": ("metrics.csv", "env_steps", "mean_return_100"),
    "return_seconds": ("metrics.csv", "seconds", "mean_return_100"),
    "eval_steps": ("evaluations.csv", "env_steps", "eval_mean"),
    "eval_seconds": ("evaluations.csv", "seconds", "eval_mean"),
    "steps_per_second": ("metrics.csv", "seconds", "steps_per_second"),
    "replay_size": ("metrics.csv", "seconds", "replay_size"),
    "updates_per_second": ("metrics.csv", "seconds", "updates_per_second"),
    "train_value_loss": ("learner_metrics.csv", "env_steps", "train/value_loss"),
    "train_q_mean": ("learner_metrics.csv", "env_steps", "train/q_mean"),
    "rollout_exploration_rate": ("learner_metrics.csv", "env_steps", "rollout/exploration_rate"),
}


def csv_points(folder, file, xcol, ycol):
    if file == "learner_metrics.csv":
        pts = [(number(r["env_steps"]), number(r["value"])) for r in rows(os.path.join(folder, file)) if r["name"] == ycol]
    else:
        pts = [(number(r[xcol]), number(r[ycol])) for r in rows(os.path.join(folder, file))]
    return [p for p in pts if math.isfinite(p[0]) and math.isfinite(p[1])]


def test_points_are_the_csv_values(ddsrl, runs, tmp_path):
    out = tmp_path / "report.html"
    done = report(ddsrl, out, [runs["ppo1"], runs["dqn"]])
    page = parse(out)
    assert set(page.figures) == set(done["figures"])
    for needed in ("return_steps", "eval_steps", "steps_per_second", "train_value_loss", "train_q_mean",
                   "rollout_exploration_rate", "train_grad_norm", "train_explained_variance", "replay_size"):
        assert needed in page.figures, f"a figure {needed}: {sorted(page.figures)}"
    checked = 0
    for fid, (file, xcol, ycol) in COLUMNS.items():
        fig = page.figures.get(fid)
        if fig is None:
            continue
        plot = fig["plot"]
        # Half a hundredth of a pixel (the coordinates' rounding), in data units, and a little more.
        tx = 0.006 * (plot["x-hi"] - plot["x-lo"]) / (plot["right"] - plot["left"])
        ty = 0.006 * (plot["y-hi"] - plot["y-lo"]) / (plot["bottom"] - plot["top"])
        for s in fig["series"]:
            assert s["kind"] == "run", "two different runs: no median"
            expected = csv_points(s["run"], file, xcol, ycol)
            assert len(s["xy"]) == len(expected) == s["points"], \
                f"{fid} of {s['run']}: {len(s['xy'])} points drawn, {len(expected)} CSV rows"
            for (px, py), (ex, ey) in zip(s["xy"], expected):
                x, y = data_of(plot, px, py)
                assert abs(x - ex) <= tx + 1e-9 * abs(ex) and abs(y - ey) <= ty + 1e-9 * abs(ey), \
                    f"{fid} of {s['run']}: drawn ({x}, {y}), CSV ({ex}, {ey})"
                checked += 1
    assert checked > 20, f"only {checked} points checked"
    text = out.read_text()
    for forbidden in ("http://", "https://", "src=", "<link", "@import"):
        assert forbidden not in text.replace("http://www.w3.org/2000/svg", ""), \
            f"the page fetches nothing: it has {forbidden!r}"


def decode_png(path):
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, width, height = 8, b"", 0, 0
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + length]
        assert struct.unpack(">I", data[at + 8 + length:at + 12 + length])[0] == zlib.crc32(kind + body), kind
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
            assert (depth, color) == (8, 2), "8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    raw, stride, pixels = zlib.decompress(idat), width * 3, bytearray()
    for y in range(height):
        line = raw[y * (stride + 1):(y + 1) * (stride + 1)]
        assert line[0] == 1, "filter Sub"
        row = bytearray(line[1:])
        for i in range(3, stride):
            row[i] = (row[i] + row[i - 3]) & 0xFF
        pixels += row
    return width, height, pixels


def test_png_export(ddsrl, runs, tmp_path):
    out, png = tmp_path / "report.html", tmp_path / "png"
    done = report(ddsrl, out, [runs["ppo1"]], "--png", str(png), "--width", "640", "--height", "360")
    page = parse(out)
    assert len(done["pngs"]) == len(page.figures) > 10
    for fid in ("return_steps", "eval_steps", "train_value_loss"):
        width, height, pixels = decode_png(png / f"{fid}.png")
        assert (width, height) == (640, 360)
        series = page.figures[fid]["series"][0]
        color = tuple(int(series["stroke"][i:i + 2], 16) for i in (1, 3, 5))
        for px, py in series["xy"]:
            x, y = int(px), int(py)
            got = tuple(pixels[3 * (y * width + x):3 * (y * width + x) + 3])
            assert sum(abs(a - b) for a, b in zip(got, color)) < 120, \
                f"{fid}.png at ({x}, {y}) shows the line's colour {color}: {got}"
        assert os.path.getsize(png / f"{fid}.png") < 200_000
    # Written whole or not at all (a temporary file renamed over it): none is left beside them;
    # a destination that is not a regular file is written through.
    assert not [n for n in os.listdir(png) if ".tmp-" in n], os.listdir(png)
    r = subprocess.run([ddsrl, "report", runs["ppo1"], "-o", "/dev/stdout"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.lstrip().startswith("<!DOCTYPE html>"), (r.stderr[-300:], r.stdout[:80])
    link = tmp_path / "linked.html"
    os.symlink(out, link)
    r = subprocess.run([ddsrl, "report", runs["ppo1"], "-o", str(link)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and link.is_symlink(), "a link is written through, not replaced"
    # A --png that cannot be a folder fails before the page is written.
    r = subprocess.run([ddsrl, "report", runs["ppo1"], "-o", str(tmp_path / "none.html"), "--png", "/dev/null"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "/dev/null" in r.stderr and not (tmp_path / "none.html").exists(), r.stderr[-300:]
    # Never over its own input.
    copy = tmp_path / "copy"
    shutil.copytree(runs["ppo1"], copy)
    before = (copy / "metrics.csv").read_bytes()
    (copy / "checkpoints").mkdir(exist_ok=True)
    (copy / "checkpoints" / "ck").write_bytes(b"policy")
    for name in ("metrics.csv", "summary.json", "config.yaml", "checkpoints/ck"):
        r = subprocess.run([ddsrl, "report", str(copy), "-o", str(copy / name)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and "a file of a run folder this report reads" in r.stderr, (name, r.stderr[-300:])
    assert (copy / "metrics.csv").read_bytes() == before
    assert (copy / "checkpoints" / "ck").read_bytes() == b"policy"
    r = subprocess.run([ddsrl, "report", str(copy), "-o", str(copy / "report.html"), "--png", str(copy / "figures")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"a report's own files may go inside the run folder: {r.stderr[-300:]}"


def test_seeds_median_and_range(ddsrl, runs, tmp_path):
    out = tmp_path / "report.html"
    report(ddsrl, out, [runs["ppo1"], runs["ppo2"]])
    page = parse(out)
    fig = page.figures["return_steps"]
    kinds = [s["kind"] for s in fig["series"]]
    assert kinds.count("run") == 2 and kinds.count("median") == 1, kinds
    median = next(s for s in fig["series"] if s["kind"] == "median")
    assert "median of 2 runs" in median["label"]
    assert 'class="band"' in out.read_text(), "the range is shaded"
    # The median lies within the two runs wherever both have data.
    plot = fig["plot"]
    assert all(plot["top"] - 0.01 <= y <= plot["bottom"] + 0.01 for _, y in median["xy"])


def test_bad_run_folders(ddsrl, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    r = subprocess.run([ddsrl, "report", str(empty), "-o", str(tmp_path / "r.html")], capture_output=True, text=True)
    assert r.returncode == 1 and "no metrics.csv" in r.stderr, r.stderr
    (empty / "metrics.csv").write_text("seconds,env_steps\n1,2,3\n4,5\n")
    r = subprocess.run([ddsrl, "report", str(empty), "-o", str(tmp_path / "r.html")], capture_output=True, text=True)
    assert r.returncode == 1 and "metrics.csv:2: 3 cells" in r.stderr, r.stderr
    r = subprocess.run([ddsrl, "report", str(tmp_path / "nothing")], capture_output=True, text=True)
    assert r.returncode == 64, r.stderr


def chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_in_headless_chromium(ddsrl, runs, tmp_path):
    browser = chromium()
    if browser is None:
        pytest.skip("no chromium binary on PATH (Debian package: chromium)")
    out = tmp_path / "report.html"
    report(ddsrl, out, [runs["ppo1"], runs["ppo2"], runs["dqn"]])
    profile = tmp_path / "profile"
    flags = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]
    url = out.as_uri()
    dom = subprocess.run(flags + ["--dump-dom", url], capture_output=True, text=True, timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    console = [line for line in dom.stderr.splitlines() if ":CONSOLE(" in line or "Uncaught" in line]
    assert not console, f"the page logged to the console: {console}"
    loaded = Figures()
    loaded.feed(dom.stdout)
    check = loaded.selfcheck or {}
    assert check.get("data-status") == "ok", f"the page's self-check after its script ran: {check}"
    assert len(loaded.figures) == len(parse(out).figures)
    shot = tmp_path / "report.png"
    r = subprocess.run(flags + ["--window-size=1500,2400", f"--screenshot={shot}", url], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
    width, height, pixels = decode_png_any(shot)
    assert (width, height) == (1500, 2400)
    assert len(set(pixels[i:i + 3] for i in range(0, len(pixels), 3 * 997))) > 5, "the screenshot is not blank"


def decode_png_any(path):
    """Width, height and RGB bytes of a PNG as Chromium writes it (8-bit RGB or RGBA, any filter)."""
    with open(path, "rb") as f:
        data = f.read()
    at, idat = 8, b""
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    assert depth == 8 and color in (2, 6), (depth, color)
    bpp = 3 if color == 2 else 4
    raw, stride, prev, out = zlib.decompress(idat), width * bpp, bytearray(width * bpp), bytearray()
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 0xFF
            elif f == 2:
                line[i] = (line[i] + b) & 0xFF
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 0xFF
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 0xFF
        prev = line
        for x in range(width):
            out += line[x * bpp:x * bpp + 3]
    return width, height, bytes(out)
