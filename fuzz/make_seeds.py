#!/usr/bin/python3
"""Writes the small seed corpora of the fuzz targets into fuzz/corpus/<target>/ (checked in; run again
only when a format changes). One or a few valid inputs per reader, so that the fuzzer starts from the
accepted format rather than from nothing. TIFF seeds are made by `padepth encode` (give its path)."""
import io
import json
import os
import struct
import subprocess
import sys

import numpy as np
from sensor_msgs.msg import CameraInfo, Image, Imu
from geometry_msgs.msg import TransformStamped
from tf2_msgs.msg import TFMessage

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def put(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


cols = ("id,scene_id,pitch_rad,roll_rad,cam_height_m,fx,fy,cx,cy,width_px,height_px,"
        "T00,T01,T02,T03,T10,T11,T12,T13,T20,T21,T22,T23")
# Optical camera looking horizontally (pitch 90 deg) along world +y, 1.5 m up: x_c = x_w,
# y_c = -z_w, z_c = y_w, so T_world_cam has columns (1,0,0), (0,0,-1), (0,1,0).
row = "{id},0,1.5707963267948966,0,1.5,300,300,159.5,119.5,320,240,1,0,0,0,0,0,1,0,0,-1,0,1.5"
put("frames_csv", "two_rows.csv", cols + "\n" + row.format(id=0) + "\n" + row.format(id=1) + "\r\n")
put("frames_csv", "frame_list.txt", "# test frames\n0\n 1 \n\n")

put("pose_pool", "pool.csv", "# generator=padepth poses\n# seed=7\n# scene_seed=11\n# scene.room_min_m=3.5\n"
    "id,scene_id,x,y,z,yaw_rad,pitch_rad,roll_rad\n0,0,1.25,-0.5,1.42,0.3,1.6,0.01\n1,2,0,0,0.2,-3,0.2,-0.5\n")


def npy(a):
    b = io.BytesIO()
    np.save(b, a.astype("<f4"))
    return b.getvalue()


put("npy", "plane_3x4.npy", npy(np.arange(12).reshape(3, 4)))
put("npy", "planes_2x2x3.npy", npy(np.array([[[0, 1, np.nan], [2, 3, 4]], [[-1, np.inf, 0], [5, 6, 7]]])))

good = {"format": "pose_aware_depth.model/1", "kind": "depth",
        "architecture": {"name": "unet", "base_width": 16, "poolings": 3},
        "input": {"width": 160, "height": 120, "channels": 4, "layout": ["r", "g", "b", "cpp"],
                  "rgb_range": [-1.0, 1.0]},
        "pose_encoding": "cpp", "ceiling_m": 3.0, "clip_tau_m": 20.0,
        "depth": {"min_m": 1.0, "max_m": 10.0}, "training": {"steps": 10}}
put("model_contract", "depth_cpp.json", json.dumps(good))
put("model_contract", "pose.json", json.dumps({"format": "pose_aware_depth.model/1", "kind": "pose",
                                               "input": {"width": 64, "height": 48, "channels": 3}}))

with open(os.path.join(ROOT, "config", "default.yaml")) as f:
    put("yaml_config", "default.yaml", f.read())
put("yaml_config", "namespaced.yaml", "depth:\n  pose_source: 'fixed'\n  fixed_pitch_deg: 80 # tilted\n"
    "  imu_accel_gate_sigma: .inf\n  on_stale_pose: last\n")


def wire(msg):
    b = io.BytesIO()
    msg.serialize(b)
    return b.getvalue()


img = Image(height=2, width=3, encoding="rgb8", step=9, data=bytes(range(18)))
img.header.frame_id = "camera_optical"
gt = Image(height=2, width=3, encoding="32FC1", step=12, data=struct.pack("<6f", 1, 2, 3, float("nan"), 5, 6))
info = CameraInfo(height=2, width=3, distortion_model="plumb_bob", D=[0.0] * 5,
                  K=[2, 0, 1, 0, 2, 0.5, 0, 0, 1], P=[2, 0, 1, 0, 0, 2, 0.5, 0, 0, 0, 1, 0])
imu = Imu()
imu.linear_acceleration.z = 9.81
imu.orientation_covariance[0] = -1
tf = TFMessage(transforms=[TransformStamped()])
tf.transforms[0].header.frame_id = "odom"
tf.transforms[0].child_frame_id = "/camera"
tf.transforms[0].transform.rotation.w = 1.0


def record(kind, payload):
    return bytes([kind]) + struct.pack("<I", len(payload)) + payload


put("bag_stream", "one_of_each.bin", record(3, wire(tf)) + record(2, wire(imu)) + record(0, wire(img)) +
    record(1, wire(info)) + record(0, wire(gt)))
put("ros_messages", "small.bin", bytes([1, 3, 1, 2]) + b"rgb8" + bytes(range(40)))

if len(sys.argv) > 1:  # padepth: TIFF seeds from `padepth encode`
    d = os.path.join(HERE, "corpus", "tiff")
    os.makedirs(d, exist_ok=True)
    for variant, name in (("atan", "one_page.tif"), ("naive", "three_pages.tif")):
        subprocess.run([sys.argv[1], "encode", "--width", "4", "--height", "3", "--fx", "3", "--pitch-deg", "80",
                        "--roll-deg", "5", "--cam-height-m", "1.2", "--variant", variant,
                        "--out", os.path.join(d, name)], check=True, stdout=subprocess.DEVNULL)
