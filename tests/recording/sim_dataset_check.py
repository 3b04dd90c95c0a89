"""Reads the dataset `airec sim teleop --record` wrote the way ACT's training code does (per episode: `sim`,
qpos/qvel/action at a step, the images of each camera channel-last uint8; across episodes: qpos and action
stacked for the normalisation statistics), and checks that it is a real recording: the images are renders that
change over the episode and differ between cameras, the follower's arm joints follow the leaders' joints, the
action is the safety layer's output next to the raw target, and the per-episode figures are stored.

Usage: /usr/bin/python3 sim_dataset_check.py DIR EPISODES STEPS SHC(on|off) H W
"""
import os
import sys

import h5py
import numpy as np

CAMERAS = ["head", "left_wrist", "right_wrist"]
D, LEADER = 21, 18
ARM_JOINTS = [a * 9 + j for a in range(2) for j in range(8)]  # the follower's arm joints in qpos
LEADER_JOINTS = [a * 9 + j for a in range(2) for j in range(8)]  # the same joints in /leader/qpos


def expect(cond, what):
    if not cond:
        print("FAIL " + what)
        sys.exit(1)
    print("ok   " + what)


def main():
    folder, episodes, steps, shc, h, w = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], int(
        sys.argv[5]), int(sys.argv[6])
    all_qpos, all_action = [], []
    for i in range(episodes):
        path = os.path.join(folder, f"episode_{i}.hdf5")
        with h5py.File(path, "r") as root:
            expect(bool(root.attrs["sim"]) is True, f"episode {i}: sim")
            expect(bool(root.attrs["shc_enabled"]) == (shc == "on"), f"episode {i}: shc_enabled {shc}")
            qpos = root["/observations/qpos"][()]
            qvel = root["/observations/qvel"][()]
            effort = root["/observations/effort"][()]
            action = root["/action"][()]
            raw = root["/action_raw"][()]
            leader = root["/leader/qpos"][()]
            stamps = root["/timestamps_ns"][()]
            expect(qpos.shape == (steps, D) and qpos.dtype == np.float64, f"episode {i}: qpos {qpos.shape}")
            expect(qvel.shape == (steps, D) and effort.shape == (steps, D), f"episode {i}: qvel, effort")
            expect(action.shape == (steps, D) and raw.shape == (steps, D), f"episode {i}: action, action_raw")
            expect(leader.shape == (steps, LEADER), f"episode {i}: leader/qpos")
            expect(np.all(np.diff(stamps.astype(np.int64)) == 20_000_000), f"episode {i}: one sample per 20 ms")
            images = {}
            for cam in CAMERAS:
                im = root[f"/observations/images/{cam}"]
                expect(im.shape == (steps, h, w, 3) and im.dtype == np.uint8, f"episode {i}: {cam} {im.shape}")
                images[cam] = im[()]
            figures = dict(root["/figures"].attrs)
            for name in ("latency_p50_us", "latency_p99_us", "latency_max_us", "dropped_frames",
                         "clipped_commands", "stale_holds", "estops", "tracking_rms_rad_left_joint1"):
                expect(name in figures, f"episode {i}: figure {name}")
            expect(0 < figures["latency_p50_us"] <= figures["latency_p99_us"] <= figures["latency_max_us"],
                   f"episode {i}: latency p50 <= p99 <= max ({figures['latency_p50_us']:.0f} us)")
        # Real renders: not constant in an image, changing over the episode, the cameras differ.
        for cam in CAMERAS:
            expect(images[cam][0].std() > 5.0, f"episode {i}: {cam} is not a flat image")
            change = np.abs(images[cam][-1].astype(int) - images[cam][0].astype(int)).mean()
            expect(change > 0.2, f"episode {i}: {cam} changes as the robot moves ({change:.2f})")
        expect(np.abs(images["head"][0].astype(int) - images["left_wrist"][0].astype(int)).mean() > 5.0,
               f"episode {i}: the head and the wrist cameras see different things")
        # The follower follows the leaders: per arm joint, within the servos' tracking, and it moves.
        gap = np.abs(qpos[:, ARM_JOINTS] - leader[:, LEADER_JOINTS])
        expect(gap.mean() < 0.05, f"episode {i}: follower arm joints follow the leaders (mean gap {gap.mean():.4f} rad)")
        moved = np.ptp(qpos[:, ARM_JOINTS], axis=0).max()
        expect(moved > 0.02, f"episode {i}: the follower moved ({moved:.3f} rad)")
        # The action is what the follower was told: next to the raw target, inside the limits.
        # (NaN in action_raw: that tick's step had no new leader state, docs/dataset.md.)
        expect(np.isfinite(raw[:, ARM_JOINTS]).mean() > 0.5, f"episode {i}: action_raw holds raw targets")
        lag = np.nanmax(np.abs(action[:, ARM_JOINTS] - raw[:, ARM_JOINTS]))
        expect(lag < 0.2, f"episode {i}: action within the velocity limit's lag of action_raw ({lag:.3f} rad)")
        all_qpos.append(qpos)
        all_action.append(action)
        # ACT's __getitem__: an observation at a step, images turned channel-first.
        start = steps // 2
        stacked = np.stack([images[c][start] for c in CAMERAS], axis=0)
        expect(np.einsum("khwc->kchw", stacked).shape == (3, 3, h, w), f"episode {i}: channel-first images")
    # ACT's get_norm_stats: one tensor over every episode.
    q = np.concatenate(all_qpos, axis=0)
    a = np.concatenate(all_action, axis=0)
    expect(q.shape == (episodes * steps, D) and a.shape == q.shape, "stacked qpos and action")
    expect(np.all(np.isfinite(q)) and np.all(np.isfinite(a)), "finite values")
    expect(np.all(q.std(axis=0)[ARM_JOINTS] > 0.0), "every arm joint varies over the dataset")
    try:
        import torch  # noqa: F401 (python3-torch: the tensor ACT trains on, if present)
        t = torch.from_numpy(q).float()
        expect(tuple(t.shape) == (episodes * steps, D), "as a torch tensor")
    except ImportError:
        print("note torch not installed: the numpy stack is what get_norm_stats makes")


main()
