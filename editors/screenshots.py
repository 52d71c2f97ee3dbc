"""Screenshots of the terminal editors for the README: Neovim and Emacs run in a tmux session on a
copy of examples/differential-drive.dcml with its scenario, the Simulate command is run, and the
pane (with its colours) is drawn to docs/images/nvim.png and emacs.png with Pillow.

    .venv/bin/python editors/screenshots.py        # needs tmux, nvim, emacs (elpa-eglot), the sim extra
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
IMAGES = REPO / "docs" / "images"
SERVER = [sys.executable, "-I", "-m", "dcml.lsp", "--stdio"]  # -I: nothing of the current folder on sys.path
COLUMNS, ROWS = 120, 40
FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"
#: xterm's 16 colours
BASIC = [
    (0, 0, 0), (205, 0, 0), (0, 205, 0), (205, 205, 0), (0, 0, 238), (205, 0, 205), (0, 205, 205), (229, 229, 229),
    (127, 127, 127), (255, 0, 0), (0, 255, 0), (255, 255, 0), (92, 92, 255), (255, 0, 255), (0, 255, 255),
    (255, 255, 255),
]  # fmt: skip
FG, BG = (220, 220, 220), (30, 30, 30)


def colour256(n: int) -> tuple[int, int, int]:
    if n < 16:
        return BASIC[n]
    if n < 232:
        n -= 16
        steps = [0, 95, 135, 175, 215, 255]
        return steps[n // 36], steps[(n // 6) % 6], steps[n % 6]
    grey = 8 + 10 * (n - 232)
    return grey, grey, grey


def cells(capture: str) -> list[list[tuple[str, tuple, tuple]]]:
    """The pane as rows of (character, foreground, background), from `tmux capture-pane -e`."""
    rows = []
    fg, bg, reverse = FG, BG, False
    for line in capture.split("\n")[:ROWS]:
        row = []
        for part in re.split(r"(\x1b\[[0-9;:]*m)", line):
            if part.startswith("\x1b["):
                codes = [int(c) if c else 0 for c in re.split("[;:]", part[2:-1])] or [0]
                i = 0
                while i < len(codes):
                    c = codes[i]
                    if c == 0:
                        fg, bg, reverse = FG, BG, False
                    elif c == 7:
                        reverse = True
                    elif c == 27:
                        reverse = False
                    elif 30 <= c <= 37 or 90 <= c <= 97:
                        fg = BASIC[c - 30 if c < 90 else c - 82]
                    elif 40 <= c <= 47 or 100 <= c <= 107:
                        bg = BASIC[c - 40 if c < 100 else c - 92]
                    elif c == 39:
                        fg = FG
                    elif c == 49:
                        bg = BG
                    elif c in (38, 48) and i + 1 < len(codes):
                        if codes[i + 1] == 5 and i + 2 < len(codes):
                            value, i = colour256(codes[i + 2]), i + 2
                        elif codes[i + 1] == 2 and i + 4 < len(codes):
                            value, i = tuple(codes[i + 2 : i + 5]), i + 4
                        else:
                            value = FG if c == 38 else BG
                        if c == 38:
                            fg = value
                        else:
                            bg = value
                    i += 1
            else:
                for ch in part:
                    row.append((ch, bg if reverse else fg, fg if reverse else bg))
        rows.append(row)
    return rows


def render(capture: str, out: Path) -> None:
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.truetype(FONT, 15)
    width, height = int(font.getlength("M")) + 0, 19
    image = Image.new("RGB", (COLUMNS * width + 16, ROWS * height + 16), BG)
    draw = ImageDraw.Draw(image)
    for y, row in enumerate(cells(capture)):
        for x, (ch, fg, bg) in enumerate(row[:COLUMNS]):
            left, top = 8 + x * width, 8 + y * height
            if bg != BG:
                draw.rectangle([left, top, left + width - 1, top + height - 1], fill=bg)
            if ch.strip():
                draw.text((left, top + 1), ch, font=font, fill=fg)
    image.save(out, optimize=True)


def tmux(*args: str) -> str:
    return subprocess.run(["tmux", *args], capture_output=True, text=True, check=True).stdout


def shoot(name: str, command: list[str], keys: list[tuple[str, float]], out: Path) -> None:
    session = f"dcml-shot-{name}"
    subprocess.run(["tmux", "kill-session", "-t", session], capture_output=True)
    tmux("new-session", "-d", "-s", session, "-x", str(COLUMNS), "-y", str(ROWS), "-e", "TERM=xterm-256color",
         *command)  # fmt: skip
    try:
        for key, wait in keys:
            if key:
                tmux("send-keys", "-t", session, key, "Enter")
            time.sleep(wait)
        render(tmux("capture-pane", "-e", "-p", "-t", session), out)
    finally:
        subprocess.run(["tmux", "kill-session", "-t", session], capture_output=True)


def project(root: Path) -> Path:
    (root / ".git").mkdir(parents=True)
    model = root / "differential-drive.dcml"
    shutil.copy(REPO / "examples" / "differential-drive.dcml", model)
    shutil.copy(REPO / "examples" / "differential-drive-circle.toml", root)
    return model


def main() -> int:
    IMAGES.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="dcml-") as tmp:
        demo = Path("/tmp/dcml-demo")  # a short path to show; replaced on every run
        shutil.rmtree(demo, ignore_errors=True)
        model = project(demo / "robot")
        init = Path(tmp) / "init.lua"
        init.write_text(
            f"vim.opt.runtimepath:prepend({str(REPO / 'editors' / 'nvim')!r})\n"
            "vim.cmd('filetype plugin indent on') vim.cmd('syntax on') vim.opt.swapfile = false\n"
            "vim.opt.termguicolors = true vim.opt.number = true\n"
            f"require('dcml').setup({{ cmd = {{ {', '.join(repr(a) for a in SERVER)} }}, open_image = false }})\n",
            encoding="utf-8",
        )
        nvim = shutil.which("nvim") if len(sys.argv) < 2 else sys.argv[1]
        shoot(
            "nvim",
            [nvim, "-u", str(init), "-c", "normal 14G", str(model)],
            [("", 4), (":DcmlSimulate", 6)],
            IMAGES / "nvim.png",
        )
        elisp = (
            '(progn (dolist (d (file-expand-wildcards "/usr/share/emacs/site-lisp/elpa/*")) '
            "(add-to-list (quote load-path) d)) (require (quote eglot)) "
            f"(load {json.dumps(str(REPO / 'editors' / 'emacs' / 'dcml-mode.el'))}) "
            f"(setq dcml-lsp-command (list {' '.join(json.dumps(a) for a in SERVER)})) "
            f"(find-file {json.dumps(str(model))}) (apply (function eglot) (eglot--guess-contact)) "
            "(goto-char (point-max)) "
            f"(run-with-timer 4 nil (lambda () (with-current-buffer (get-file-buffer {json.dumps(str(model))}) "
            "(dcml-simulate)))))"
        )
        shoot("emacs", ["emacs", "-nw", "-Q", "--eval", elisp], [("", 10)], IMAGES / "emacs.png")
        shutil.rmtree(demo, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
