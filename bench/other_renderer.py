#!/usr/bin/env python3
"""An independent kitchen renderer, for held-out evaluation of the food-state probes only.

It shares no code, shapes or colours with the simulator in src/robot/sim/render.rs: an
oblique camera sees the vessel as an ellipse on a textured worktop, lit from one side,
with its own white balance, auto-exposure that reacts to the scene, exposure flicker,
sensor noise, steam bursts, an arm with a spatula passing over the food, and JPEG
compression at a chosen size. Butter is an irregular slab foaming into a spreading pool,
egg white sets in noisy patches from the edge while its rim browns, water gets bottom
bubbles, then rising rings, then a churning rolling boil.

Each timeline is a directory of JPEG frames named by their time in seconds, which
`souschef eval recognize DIR@SECONDS --gaze X0,Y0,X1,Y1` reads. The change time follows
the simulator's definitions (butter 90 % melted, water at a rolling boil, egg white 85 %
set), so that a probe trained there means the same change here.

    bench/other_renderer.py --out DIR [--per-state 4] [--seed 1]

writes DIR/STATE-N/ per timeline (with --camera SEED, all through one camera, so that
probes can also be trained on some of them and evaluated on the others) and DIR/index.tsv (state, directory, change seconds,
content gaze, entire gaze). Never train or tune on these: they measure how a probe
carries over to a look it has never seen.
"""

import argparse
import math
import os
import sys

import numpy as np
from PIL import Image

STATES = ("butter", "water", "egg")
SIZES = ((160, 120), (240, 180), (320, 240), (480, 360), (640, 480))


def value_noise(rng, h, w, cells):
    """Smooth noise in [0, 1] of about `cells` cells across the width."""
    gh = max(2, int(cells * h / w) + 2)
    gw = max(2, int(cells) + 2)
    grid = rng.random((gh, gw))
    ys = np.linspace(0, gh - 1.001, h)
    xs = np.linspace(0, gw - 1.001, w)
    y0 = ys.astype(int)
    x0 = xs.astype(int)
    ty = (ys - y0)[:, None]
    tx = (xs - x0)[None, :]
    ty = ty * ty * (3 - 2 * ty)
    tx = tx * tx * (3 - 2 * tx)
    a = grid[y0][:, x0]
    b = grid[y0][:, x0 + 1]
    c = grid[y0 + 1][:, x0]
    d = grid[y0 + 1][:, x0 + 1]
    return (a * (1 - tx) + b * tx) * (1 - ty) + (c * (1 - tx) + d * tx) * ty


def over(img, colour, alpha):
    """Composites `colour` (3 values or an HxWx3 array) with per-pixel `alpha`."""
    a = np.clip(alpha, 0.0, 1.0)[..., None]
    img *= 1 - a
    img += a * np.asarray(colour, dtype=np.float32)


class Timeline:
    def __init__(self, state, seed, camera=None):
        self.state = state
        rng = np.random.default_rng(seed * 7919 + STATES.index(state))
        self.rng = rng
        # With `camera`, the camera, worktop and vessel come from that seed alone, so
        # that all timelines share one view and one gazing area, as a real kitchen's do.
        crng = np.random.default_rng(camera) if camera is not None else rng
        self.w, self.h = SIZES[crng.integers(len(SIZES))]
        self.quality = int(crng.integers(40, 96))
        self.fps = float(crng.choice([4.0, 5.0]))
        w, h = self.w, self.h
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        self.xx, self.yy = xx, yy
        # The camera looks down at an angle: the vessel is an ellipse, off centre.
        self.squash = crng.uniform(0.68, 0.9)
        self.cx = w * (0.5 + crng.uniform(-0.07, 0.07))
        self.cy = h * (0.52 + crng.uniform(-0.06, 0.06))
        self.rad = min(w, h / self.squash) * crng.uniform(0.36, 0.44)
        self.dist = np.hypot((xx - self.cx) / self.rad, (yy - self.cy) / (self.rad * self.squash))
        # Worktop: stone, wood or slate, with grain.
        kind = crng.integers(3)
        base = [np.array([0.78, 0.76, 0.72]), np.array([0.55, 0.38, 0.22]), np.array([0.2, 0.22, 0.25])][kind]
        base = base * crng.uniform(0.85, 1.1, 3)
        grain = value_noise(crng, h, w, 6) * 0.6 + value_noise(crng, h, w, 30) * 0.4
        if kind == 1:
            grain = 0.5 + 0.5 * np.sin(yy / h * crng.uniform(20, 40) + grain * 6)
        bg = base[None, None, :] * (0.8 + 0.35 * grain[..., None])
        self.background = bg.astype(np.float32)
        # Vessel: a pan (dark, non-stick) for butter and egg, a steel pot for water.
        if state == "water":
            self.vessel = np.array([0.55, 0.57, 0.6]) * crng.uniform(0.85, 1.1)
            self.inner = 0.86
        else:
            self.vessel = np.array([0.12, 0.12, 0.13]) * crng.uniform(0.7, 1.5)
            self.inner = 0.9
        # Light from one side, with a colour temperature.
        ang = rng.uniform(0, 2 * math.pi)
        self.light = (1.0 + rng.uniform(0.15, 0.4) * (((xx - w / 2) * math.cos(ang) + (yy - h / 2) * math.sin(ang)) / w)).astype(np.float32)
        self.balance = rng.uniform(0.8, 1.2, 3).astype(np.float32)
        self.balance /= self.balance.mean()
        self.exposure = rng.uniform(0.75, 1.3)
        self.flicker = rng.uniform(0.0, 0.06)
        self.noise = rng.uniform(0.005, 0.03)
        self.auto_exposure = rng.uniform(0.0, 0.6)
        self.seed = seed
        self.plan_change()
        self.plan_arm()
        self.food_noise = value_noise(rng, h, w, rng.uniform(5, 10)).astype(np.float32)
        self.fine_noise = value_noise(rng, h, w, 40).astype(np.float32)
        self.steam_fields = [value_noise(rng, h * 2, w, 4).astype(np.float32) for _ in range(2)]
        self.bubble_seed = rng.integers(1 << 30)
        # Food placement inside the vessel.
        self.fx = self.cx + rng.uniform(-0.2, 0.2) * self.rad
        self.fy = self.cy + rng.uniform(-0.2, 0.2) * self.rad * self.squash
        self.slab_angle = rng.uniform(0, math.pi)
        self.butter_colour = np.array([0.97, 0.88, 0.55]) * rng.uniform(0.9, 1.05, 3)

    def plan_change(self):
        rng = self.rng
        # Progress rises after a heating delay, slowing near the end.
        self.start = rng.uniform(3, 15)
        self.span = {"butter": rng.uniform(25, 60), "water": rng.uniform(60, 140), "egg": rng.uniform(40, 90)}[self.state]
        self.gamma = rng.uniform(0.7, 1.4)
        goal = {"butter": 0.9, "water": 0.995, "egg": 0.85}[self.state]
        # progress(t) = ((t - start) / span) ** gamma, clipped to [0, 1].
        self.change = self.start + self.span * goal ** (1 / self.gamma)
        self.duration = self.change + max(25.0, 0.6 * (self.change - self.start)) + rng.uniform(0, 10)

    def progress(self, t):
        return float(np.clip((t - self.start) / self.span, 0, 1)) ** self.gamma

    def plan_arm(self):
        rng = self.rng
        # One to three passes of an arm holding a spatula, one near the change.
        self.passes = []
        for k in range(int(rng.integers(1, 4))):
            mid = self.change + rng.uniform(-8, 8) if k == 0 else rng.uniform(5, self.duration - 5)
            self.passes.append((mid - rng.uniform(1, 3), mid + rng.uniform(1, 3), rng.uniform(0, 2 * math.pi)))
        self.sleeve = rng.uniform(0.1, 0.8, 3)
        self.tool = [np.array([0.15, 0.15, 0.15]), np.array([0.75, 0.75, 0.78]), np.array([0.62, 0.45, 0.28])][rng.integers(3)]
        self.steam_bursts = [rng.uniform(0, self.duration) for _ in range(int(rng.integers(0, 3)))]

    def gazes(self):
        def rect(f):
            rx, ry = self.rad * f, self.rad * self.squash * f
            x0 = int(max(0, self.cx - rx))
            y0 = int(max(0, self.cy - ry))
            x1 = int(min(self.w, self.cx + rx))
            y1 = int(min(self.h, self.cy + ry))
            return f"{x0},{y0},{x1},{y1}"

        return rect(0.6), rect(1.0)

    def frame(self, t):
        p = self.progress(t)
        img = self.background.copy()
        d = self.dist
        over(img, self.vessel * 0.6, (1.06 - d) / 0.02)
        rim = np.clip(1 - np.abs(d - (self.inner + 1) / 2) / 0.06, 0, 1)
        over(img, self.vessel * 1.5, rim * 0.7)
        floor = d < self.inner
        shade = 0.85 + 0.3 * (1 - d)
        img[floor] = (self.vessel * shade[floor][:, None]).astype(np.float32)
        getattr(self, "draw_" + self.state)(img, t, p)
        self.draw_steam(img, t, p)
        self.draw_arm(img, t)
        # Camera: light falloff, white balance, exposure with flicker and auto-exposure.
        img *= self.light[..., None]
        img *= self.balance
        mean = float(img.mean())
        gain = self.exposure * (0.45 / max(mean, 0.05)) ** self.auto_exposure
        gain *= 1 + self.flicker * math.sin(t * 2 * math.pi * 0.7) + 0.05 * math.sin(t / 23.0)
        img *= gain
        frng = np.random.default_rng(int(t * 1000) + self.seed * 1_000_003)
        img += frng.normal(0, self.noise, img.shape).astype(np.float32)
        out = (np.clip(img, 0, 1) ** (1 / 1.1) * 255 + 0.5).astype(np.uint8)
        return Image.fromarray(out)

    def ellipse(self, x, y, rx, ry, angle=0.0):
        c, s = math.cos(angle), math.sin(angle)
        dx, dy = self.xx - x, self.yy - y
        u = (dx * c + dy * s) / rx
        v = (-dx * s + dy * c) / ry
        return u, v

    def draw_butter(self, img, t, p):
        s = self.rad
        # The pool spreads as an irregular blob with foam while the slab shrinks.
        if p > 0.02:
            u, v = self.ellipse(self.fx, self.fy, s * (0.2 + 0.45 * p ** 0.6), s * self.squash * (0.2 + 0.45 * p ** 0.6))
            r = np.hypot(u, v) + 0.25 * (self.food_noise - 0.5)
            pool = np.clip((1 - r) / 0.08, 0, 1)
            gold = np.array([0.8, 0.6, 0.2])
            over(img, gold, pool * (0.45 + 0.2 * p))
            fr = np.random.default_rng(int(t * 10) + 77)
            foam = (self.fine_noise + 0.3 * fr.random(self.fine_noise.shape) > 1.05 - 0.25 * min(p, 1 - p) * 2)
            over(img, [0.95, 0.9, 0.75], foam * pool * 0.7)
        size = max(0.0, 1 - p) ** 0.7
        if size > 0.02:
            u, v = self.ellipse(self.fx, self.fy, s * 0.3 * size, s * 0.2 * size * self.squash, self.slab_angle)
            sq = (np.abs(u) ** 4 + np.abs(v) ** 4) ** 0.25 + 0.15 * (self.food_noise - 0.5) * p
            body = np.clip((1 - sq) / 0.1, 0, 1)
            edge = np.clip(sq / 1.0, 0, 1) ** 3
            colour = self.butter_colour[None, None, :] * (1 - 0.3 * edge[..., None])
            over(img, colour, body)

    def draw_egg(self, img, t, p):
        s = self.rad
        u, v = self.ellipse(self.fx, self.fy, s * 0.55, s * 0.55 * self.squash)
        r = np.hypot(u, v) + 0.18 * (self.food_noise - 0.5)
        white = np.clip((1 - r) / 0.05, 0, 1)
        yu, yv = self.ellipse(self.fx + 0.05 * s, self.fy - 0.03 * s, s * 0.18, s * 0.18 * self.squash)
        yr = np.hypot(yu, yv)
        yolk = np.clip((1 - yr) / 0.1, 0, 1)
        # Setting reaches each pixel by its distance from the edge plus patchy noise:
        # the opaque share of the white grows with the set fraction.
        reach = np.clip(1 - r, 0, 1) / 0.8 * 0.6 + 0.4 * self.fine_noise
        opaque = np.clip((p * 1.05 - reach) / 0.08 + 0.5, 0, 1) * (p > 0.01)
        raw = img * 0.75 + 0.25 * np.array([0.75, 0.78, 0.8], dtype=np.float32)
        set_white = np.array([0.93, 0.92, 0.88], dtype=np.float32)
        egg = raw * (1 - opaque[..., None]) + set_white * opaque[..., None]
        over(img, egg, white)
        # The rim browns once most of the white has set.
        lace = np.clip((r - 0.85) / 0.15, 0, 1) * white * max(0.0, p - 0.6) * 1.5
        over(img, [0.7, 0.5, 0.25], lace)
        glossy = np.clip(1 - np.hypot(u + 0.35, v + 0.4) / 0.2, 0, 1) * (1 - p) * 0.5
        over(img, [1, 1, 1], glossy * white)
        colour = np.array([1.0, 0.62, 0.1]) * (1 - 0.15 * p) + np.array([0.0, 0.1, 0.2]) * p
        over(img, colour[None, None, :] * (1 - 0.25 * yr[..., None] ** 2), yolk)
        over(img, [1, 1, 0.9], np.clip(1 - np.hypot(yu + 0.4, yv + 0.4) / 0.3, 0, 1) * yolk * 0.6)

    def draw_water(self, img, t, p):
        temp = 20 + 80 * p
        inside = self.dist < self.inner
        water = np.array([0.42, 0.5, 0.55], dtype=np.float32)
        over(img, water, inside * 0.55)
        rng = np.random.default_rng(int(t * self.fps) + int(self.bubble_seed))
        # Bottom bubbles from 45 °C, then rising rings, then a churning rolling boil.
        stages = [
            (45, 75, 40, 0.006, [0.3, 0.33, 0.36], 0.6),
            (70, 100, 120, 0.02, [0.92, 0.94, 0.96], 0.7),
        ]
        r_all = self.inner * self.rad
        for lo, hi, count, size, colour, strength in stages:
            k = np.clip((temp - lo) / (hi - lo), 0, 1)
            n = int(count * k * k)
            if n == 0:
                continue
            ang = rng.uniform(0, 2 * math.pi, n)
            rr = np.sqrt(rng.uniform(0, 1, n)) * r_all * 0.95
            bx = self.cx + np.cos(ang) * rr
            by = self.cy + np.sin(ang) * rr * self.squash
            br = self.rad * size * (0.5 + rng.random(n)) * (0.5 + k)
            self.dots(img, bx, by, br, colour, strength, ring=lo > 60)
        if temp >= 99.5:
            churn = np.sin(self.xx / self.rad * 18 + t * 9 + self.food_noise * 12) * np.sin(self.yy / self.rad * 15 - t * 7)
            over(img, [0.95, 0.96, 0.97], inside * np.clip(churn - 0.55, 0, 1) * 1.6)
            n = 60
            ang = rng.uniform(0, 2 * math.pi, n)
            rr = np.sqrt(rng.uniform(0, 1, n)) * r_all * 0.9
            self.dots(img, self.cx + np.cos(ang) * rr, self.cy + np.sin(ang) * rr * self.squash,
                      self.rad * 0.05 * (0.5 + rng.random(n)), [0.96, 0.97, 0.98], 0.8, ring=True)

    def dots(self, img, xs, ys, rs, colour, strength, ring):
        for x, y, r in zip(xs, ys, rs):
            r = max(r, 0.7)
            x0, x1 = int(max(0, x - r - 1)), int(min(self.w, x + r + 2))
            y0, y1 = int(max(0, y - r - 1)), int(min(self.h, y + r + 2))
            if x1 <= x0 or y1 <= y0:
                continue
            d = np.hypot(self.xx[y0:y1, x0:x1] - x, self.yy[y0:y1, x0:x1] - y) / r
            a = np.clip(1 - np.abs(d - 0.8) / 0.35, 0, 1) if ring else np.clip((1 - d) / 0.3, 0, 1)
            over(img[y0:y1, x0:x1], colour, a * strength)

    def draw_steam(self, img, t, p):
        level = 0.0
        if self.state == "water":
            level = 0.45 * np.clip((p - 0.6) / 0.4, 0, 1)
        else:
            level = 0.12 * p
        for b in self.steam_bursts:
            level += 0.35 * math.exp(-((t - b) / 1.5) ** 2)
        if level <= 0.01:
            return
        h = self.h
        shift = int(t * 6) % h
        fog = self.steam_fields[0][shift:shift + h] * 0.6 + self.steam_fields[1][(2 * shift) % h:(2 * shift) % h + h] * 0.4
        over(img, [0.93, 0.93, 0.95], np.clip(fog * 1.6 - 0.4, 0, 1) * level)

    def draw_arm(self, img, t):
        for start, end, ang in self.passes:
            if not start <= t < end:
                continue
            phase = (t - start) / (end - start)
            reach = math.sin(phase * math.pi) * 1.1
            # The arm comes in from outside the frame along `ang` towards the food.
            far = max(self.w, self.h) * 1.2
            ex = self.fx + math.cos(ang) * far * (1 - reach) * 0.6
            ey = self.fy + math.sin(ang) * far * (1 - reach) * 0.6
            sx, sy = self.fx + math.cos(ang) * far, self.fy + math.sin(ang) * far
            self.capsule(img, (sx, sy), (ex, ey), self.rad * 0.28, self.sleeve)
            tx, ty = ex - math.cos(ang) * self.rad * 0.5, ey - math.sin(ang) * self.rad * 0.5
            self.capsule(img, (ex, ey), (tx, ty), self.rad * 0.04, self.tool)
            self.capsule(img, (tx, ty), (tx - math.cos(ang) * self.rad * 0.2, ty - math.sin(ang) * self.rad * 0.2), self.rad * 0.11, self.tool)

    def capsule(self, img, a, b, r, colour):
        ax, ay = a
        bx, by = b
        dx, dy = bx - ax, by - ay
        ll = dx * dx + dy * dy + 1e-6
        tt = np.clip(((self.xx - ax) * dx + (self.yy - ay) * dy) / ll, 0, 1)
        d = np.hypot(self.xx - ax - tt * dx, self.yy - ay - tt * dy)
        a_ = np.clip((r - d) / 1.5, 0, 1)
        shade = 0.75 + 0.25 * np.clip(1 - d / max(r, 1e-3), 0, 1)
        over(img, np.asarray(colour, dtype=np.float32) * shade[..., None], a_)

    def write(self, out_dir):
        os.makedirs(out_dir, exist_ok=True)
        n = int(self.duration * self.fps)
        for i in range(n + 1):
            t = i / self.fps
            self.frame(t).save(os.path.join(out_dir, f"{t:.3f}.jpg"), quality=self.quality)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--per-state", type=int, default=4)
    ap.add_argument("--seed", type=int, default=1, help="first timeline seed")
    ap.add_argument("--states", default=",".join(STATES))
    ap.add_argument("--camera", type=int, help="one camera for all timelines, drawn from this seed")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for state in args.states.split(","):
        for i in range(args.per_state):
            seed = args.seed + i
            tl = Timeline(state, seed, args.camera)
            name = f"{state}-{i + 1}"
            tl.write(os.path.join(args.out, name))
            content, entire = tl.gazes()
            rows.append(f"{state}\t{name}\t{tl.change:.3f}\t{content}\t{entire}\t{tl.w}x{tl.h}\tq{tl.quality}")
            print(rows[-1], file=sys.stderr)
    with open(os.path.join(args.out, "index.tsv"), "w") as f:
        f.write("state\tdir\tchange_s\tcontent\tentire\tsize\tquality\n")
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
