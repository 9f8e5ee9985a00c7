"""Writes mixer_graph.svg beside this file: the ROS graph the README and the docs open with.

Plain SVG text (boxes, arrows, labels), so the file is small, the same on every run, and renders on
GitHub and in Sphinx alike. Run it after changing the picture: `python doc/figures/make_mixer_graph.py`.
"""

from __future__ import annotations

from pathlib import Path

WIDTH, HEIGHT = 820, 300
FONT = "font-family='Helvetica, Arial, sans-serif'"


def box(x: int, y: int, w: int, h: int, lines: list[str], fill: str) -> str:
    texts = []
    for i, line in enumerate(lines):
        size, weight = (15, "bold") if i == 0 else (12, "normal")
        baseline = y + h / 2 + 5 + 17 * (i - (len(lines) - 1) / 2)
        texts.append(f"<text x='{x + w // 2}' y='{baseline:.0f}' text-anchor='middle' font-size='{size}' "
                     f"font-weight='{weight}' {FONT}>{line}</text>")
    return f"<rect x='{x}' y='{y}' width='{w}' height='{h}' rx='8' fill='{fill}' stroke='#333'/>" + "".join(texts)


def arrow(points: list[tuple[int, int]], label: str = "", at: tuple[int, int] | None = None) -> str:
    path = " ".join(f"{'M' if i == 0 else 'L'}{x},{y}" for i, (x, y) in enumerate(points))
    text = ""
    if label and at is not None:
        text = f"<text x='{at[0]}' y='{at[1]}' text-anchor='middle' font-size='12' {FONT} fill='#222'>{label}</text>"
    return f"<path d='{path}' fill='none' stroke='#333' stroke-width='1.5' marker-end='url(#head)'/>{text}"


def svg() -> str:
    parts = [
        f"<svg xmlns='http://www.w3.org/2000/svg' width='{WIDTH}' height='{HEIGHT}' viewBox='0 0 {WIDTH} {HEIGHT}'>",
        "<defs><marker id='head' markerWidth='10' markerHeight='8' refX='9' refY='4' orient='auto'>"
        "<path d='M0,0 L10,4 L0,8 z' fill='#333'/></marker></defs>",
        f"<rect width='{WIDTH}' height='{HEIGHT}' fill='white'/>",
        box(20, 110, 170, 70, ["simulator or robot", "queue_sim, cartpole_sim,", "diffdrive_sim, ..."], "#e8f0fe"),
        box(300, 40, 170, 44, ["controller 1", "your existing node"], "#fef7e0"),
        box(300, 123, 170, 44, ["controller 2", "your existing node"], "#fef7e0"),
        box(300, 206, 170, 44, ["controller M", "your existing node"], "#fef7e0"),
        box(600, 100, 200, 90,
            ["mixer", "samples m ~ softmax(theta),", "forwards controller m,", "learns theta (ACIL)"], "#e6f4ea"),
        box(600, 10, 200, 44, ["joystick, e-stop", "twist_mux inputs and locks"], "#f3e8fd"),
        arrow([(190, 130), (300, 62)], "state", (238, 88)),
        arrow([(190, 145), (300, 145)]),
        arrow([(190, 160), (300, 228)]),
        arrow([(470, 62), (600, 125)], "controllers/<name>/command", (568, 82)),
        arrow([(470, 145), (600, 145)]),
        arrow([(470, 228), (600, 165)]),
        arrow([(700, 54), (700, 100)]),
        arrow([(700, 190), (700, 285), (105, 285), (105, 180)], "command (cmd_vel): one controller's, each tick",
              (400, 278)),
        arrow([(105, 110), (105, 22), (560, 22), (600, 118)], "state, reward", (330, 16)),
        "</svg>",
    ]
    return "\n".join(parts).replace("<name>", "&lt;name&gt;") + "\n"


if __name__ == "__main__":
    target = Path(__file__).with_name("mixer_graph.svg")
    target.write_text(svg())
    print(f"wrote {target}")
