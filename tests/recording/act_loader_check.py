"""Reads a dataset folder the way ACT's training code does, written from the layout (docs/dataset.md), not
copied from ACT: per episode, the root attribute `sim`, qpos/qvel/action at a start step and the action
sequence from it, one image per camera channel-last uint8 turned channel-first; across episodes, qpos and
action of every episode stacked into one array for the normalisation statistics (ACT's get_norm_stats needs
equal lengths). Checks shapes, dtypes and values against what record_test_episodes writes
(tests/support/recording_samples.hpp).

Usage: /usr/bin/python3 act_loader_check.py DIR EPISODES STEPS
"""
import os
import sys

import h5py
import numpy as np

CAMERAS = ["head", "left_wrist", "right_wrist"]
D, LEADER = 21, 18


def value(row, which, i):
    return row * 0.5 + which * 1000.0 + i * 0.03125


def image(row, camera, shape):
    flat = np.arange(int(np.prod(shape)), dtype=np.int64)
    return ((row * 7 + camera * 31 + flat * 13 + flat // 97) & 0xFF).astype(np.uint8).reshape(shape)


def expect(cond, what):
    if not cond:
        print("FAIL " + what)
        sys.exit(1)


def load_episode_like_act(path, start_ts):
    """ACT's EpisodicDataset.__getitem__: one observation at start_ts, the actions from there on."""
    with h5py.File(path, "r") as root:
        is_sim = root.attrs["sim"]
        episode_len = root["/action"].shape[0]
        qpos = root["/observations/qpos"][start_ts]
        qvel = root["/observations/qvel"][start_ts]
        images = {cam: root[f"/observations/images/{cam}"][start_ts] for cam in CAMERAS}
        # Real-robot episodes' actions lag by one step in ACT; simulated ones start at start_ts.
        action = root["/action"][max(0, start_ts - (0 if is_sim else 1)):]
    padded = np.zeros((episode_len, D), np.float32)
    padded[: len(action)] = action
    stacked = np.stack([images[cam] for cam in CAMERAS], axis=0)  # k h w c
    channel_first = np.einsum("khwc->kchw", stacked)
    return is_sim, episode_len, qpos, qvel, images, action, padded, channel_first


def main():
    folder, episodes, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    paths = [os.path.join(folder, f"episode_{i}.hdf5") for i in range(episodes)]
    for p in paths:
        expect(os.path.exists(p), p + " missing")

    for path in paths:
        start_ts = steps // 3
        is_sim, episode_len, qpos, qvel, images, action, padded, chw = load_episode_like_act(path, start_ts)
        expect(isinstance(is_sim, (bool, np.bool_)) and bool(is_sim), f"{path}: sim is {is_sim!r}")
        expect(episode_len == steps, f"{path}: {episode_len} steps")
        expect(qpos.dtype == np.float64 and qpos.shape == (D,), f"{path}: qpos {qpos.dtype} {qpos.shape}")
        expect(np.array_equal(qpos, [value(start_ts, 0, i) for i in range(D)]), f"{path}: qpos values")
        expect(np.array_equal(qvel, [value(start_ts, 1, i) for i in range(D)]), f"{path}: qvel values")
        expect(action.shape == (steps - start_ts, D), f"{path}: action {action.shape}")
        expect(np.array_equal(action[0], [value(start_ts, 3, i) for i in range(D)]), f"{path}: action values")
        expect(padded.shape == (steps, D), f"{path}: padded action {padded.shape}")
        for k, cam in enumerate(CAMERAS):
            img = images[cam]
            expect(img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3, f"{path}: {cam} {img.dtype} {img.shape}")
            expect(np.array_equal(img, image(start_ts, k, img.shape)), f"{path}: {cam} pixels")
        expect(chw.shape == (3, 3) + images["head"].shape[:2], f"{path}: channel-first stack {chw.shape}")
        with h5py.File(path, "r") as root:
            expect(root["/observations/effort"].dtype == np.float64, "effort dtype")
            expect(root["/action_raw"].shape == (steps, D), "action_raw shape")
            expect(root["/leader/qpos"].shape == (steps, LEADER), "leader qpos shape")
            ts = root["/timestamps_ns"][()]
            expect(ts.dtype == np.uint64 and np.all(np.diff(ts.astype(np.int64)) == 20_000_000), "timestamps_ns")
            names = [n.decode() if isinstance(n, bytes) else n for n in root.attrs["joint_names"]]
            expect(len(names) == D and names[0] == "left_joint1" and names[-1] == "head_tilt", f"joint_names {names[:2]}")
            expect(root.attrs["task"] == "pick the cube", "task attribute")
            expect(bool(root.attrs["shc_enabled"]), "shc_enabled attribute")

    # ACT's get_norm_stats: every episode's qpos and action stacked into one tensor.
    all_qpos, all_action = [], []
    for path in paths:
        with h5py.File(path, "r") as root:
            all_qpos.append(root["/observations/qpos"][()])
            all_action.append(root["/action"][()])
    all_qpos, all_action = np.stack(all_qpos), np.stack(all_action)
    expect(all_qpos.shape == (episodes, steps, D), f"stacked qpos {all_qpos.shape}")
    expect(all_action.shape == (episodes, steps, D), f"stacked action {all_action.shape}")
    rows = np.arange(steps)[:, None]
    cols = np.arange(D)[None, :]
    expect(np.array_equal(all_action[0], value(rows, 3, cols)), "stacked action values")
    action_mean = all_action.mean(axis=(0, 1))
    qpos_std = np.clip(all_qpos.std(axis=(0, 1)), 1e-2, np.inf)
    expect(np.allclose(action_mean, value((steps - 1) / 2.0, 3, np.arange(D))), "action mean")
    expect(np.all(np.isfinite(qpos_std)), "qpos std")
    print(f"ok: {episodes} episodes of {steps} steps, {D} channels, cameras {CAMERAS}, read as ACT reads them")


if __name__ == "__main__":
    main()
