"""Screenshots of the built documentation site in a headless browser, to look at it as a
reader does (tables that overflow, figures too small to read, math or navigation missing).

For people, not for the test suite. Build the site first (``spintether docs``), then::

    python scripts/docs_screenshots.py                      # site of `spintether docs`
    python scripts/docs_screenshots.py --site DIR/html --out shots --screens 4
    python scripts/docs_screenshots.py models/index.html      # other pages of the site

It writes one PNG per page into ``--out`` and prints their paths; open them in any image
viewer. The browser is Chromium (``--browser`` names another Chromium-like executable);
each page is loaded from the local files, nothing is downloaded.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: the pages looked at: (name of the PNG, page of the site)
PAGES = [
    ("home", "index.html"),
    ("getting_started", "getting_started.html"),
    ("tutorial_02", "auto_tutorials/tutorial_02_controller_and_test.html"),
    ("tutorial_07", "auto_tutorials/tutorial_07_other_tools.html"),
    ("tutorial_08", "auto_tutorials/tutorial_08_orbital_maneuvering.html"),
    ("model_TwoBarTether", "models/generated/TwoBarTether.html"),
    ("api_cosim_testing", "api/generated/spintether_fmu.cosim.testing.html"),
]
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "chrome")


def find_browser(name: str | None = None) -> str:
    """The browser executable: ``name``, or the first of :data:`BROWSERS` on PATH.

    Raises
    ------
    SystemExit
        No such browser.
    """
    for candidate in ([name] if name else BROWSERS):
        path = shutil.which(candidate)
        if path:
            return path
    raise SystemExit(f"no browser found ({name or ', '.join(BROWSERS)}): install Chromium "
                     "or pass --browser")


def screenshot(browser: str, page: Path, png: Path, width: int, height: int,
               screens: int = 1) -> list[Path]:
    """PNGs of the top ``screens`` screens of ``page`` in a ``width`` x ``height`` window:
    ``png`` for one screen, else ``<png stem>_1.png``, ``_2``, ... (one per screen)."""
    with tempfile.TemporaryDirectory(prefix="docs-shot-") as scratch:
        shot = png if screens == 1 else Path(scratch) / "page.png"
        command = [browser, "--headless", "--no-sandbox", "--disable-gpu",
                   "--hide-scrollbars", f"--user-data-dir={scratch}/profile",
                   f"--window-size={width},{height * screens}", "--virtual-time-budget=5000",
                   f"--screenshot={shot}", page.resolve().as_uri()]
        done = subprocess.run(command, capture_output=True, text=True, timeout=120)
        if done.returncode != 0 or not shot.is_file():
            raise SystemExit(f"{browser} could not take {png.name} of {page}:\n{done.stderr}")
        if screens == 1:
            return [png]
        from PIL import Image       # Pillow: installed with matplotlib

        with Image.open(shot) as whole:
            tiles = []
            for k in range(screens):
                tile = png.with_name(f"{png.stem}_{k + 1}.png")
                whole.crop((0, k * height, whole.width, (k + 1) * height)).save(tile)
                tiles.append(tile)
        return tiles


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--site", type=Path, default=Path("out/docs/html"),
                        help="the built site (the folder holding index.html)")
    parser.add_argument("--out", type=Path, default=Path("out/docs/screenshots"),
                        help="folder for the PNGs")
    parser.add_argument("--width", type=int, default=1280, help="window width [px]")
    parser.add_argument("--height", type=int, default=1600, help="window height [px]")
    parser.add_argument("--screens", type=int, default=1,
                        help="screens per page, from the top (one PNG each)")
    parser.add_argument("--browser", default=None, help="browser executable")
    parser.add_argument("pages", nargs="*", metavar="PAGE",
                        help="pages of the site to shoot instead (e.g. models/index.html)")
    args = parser.parse_args(argv)
    if min(args.width, args.height, args.screens) < 1:
        parser.error("--width, --height and --screens must be positive")
    if not (args.site / "index.html").is_file():
        parser.error(f"{args.site} holds no index.html: build the site first "
                     "(spintether docs), or pass --site")
    pages = ([(Path(p).with_suffix("").as_posix().replace("/", "_"), p) for p in args.pages]
             or PAGES)
    missing = [p for _, p in pages if not (args.site / p).is_file()]
    if missing:
        parser.error(f"not in {args.site}: {', '.join(missing)}")
    browser = find_browser(args.browser)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, page in pages:
        for png in screenshot(browser, args.site / page, args.out / f"{name}.png",
                              args.width, args.height, args.screens):
            print(png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
