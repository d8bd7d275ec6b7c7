"""Writes the small export fixtures in tests/data/exports (layouts of real tools, values made up).

Run from the repository root: python tests/data/exports/make_exports.py (seeded: the same files)."""
import numpy as np
from scipy.spatial.transform import Rotation as R

D = "tests/data/exports/"
rng = np.random.default_rng(13)


def rots(n, rate=1.0, yaw_speed=0.0):
    rv = np.cumsum(rng.normal(size=(n, 3)) * 0.05 * rate, axis=0)
    r = R.from_rotvec(rv)
    if yaw_speed:
        r = R.from_euler("z", (np.arange(n) * yaw_speed)[:, None]) * r
    return r


def f(x, d=9):
    return f"{x:.{d}f}".rstrip("0").rstrip(".") if abs(x) > 0 else "0"


# 1. rostopic echo -p /imu/data (ROS 1): %time and field.header.stamp in ns
n = 30
q = rots(n).as_quat()
t0 = 1630342505123456789
lines = ["%time,field.header.seq,field.header.stamp,field.header.frame_id,field.orientation.x,field.orientation.y,"
         "field.orientation.z,field.orientation.w,field.orientation_covariance0,field.angular_velocity.x,"
         "field.angular_velocity.y,field.angular_velocity.z"]
for k in range(n):
    stamp = t0 + k * 10_000_000 + int(rng.integers(-2000, 2000))
    rec = stamp + 350_000 + int(rng.integers(0, 90_000))
    lines.append(f"{rec},{1000 + k},{stamp},imu_link,{f(q[k,0])},{f(q[k,1])},{f(q[k,2])},{f(q[k,3])},0.0001,"
                 f"{f(rng.normal() * 0.1, 6)},{f(rng.normal() * 0.1, 6)},{f(rng.normal() * 0.1, 6)}")
open(D + "ros1_rostopic_imu.csv", "w").write("\n".join(lines) + "\n")

# 2. bag2csv of geometry_msgs/PoseStamped: leaf names only (x,y,z then x,y,z,w), secs+nsecs
n = 25
q = rots(n).as_quat()
lines = ["time,.header.seq,.header.stamp.secs,.header.stamp.nsecs,.header.frame_id,x,y,z,x,y,z,w"]
s0 = 1630342505
for k in range(n):
    ns = 40_000_000 * k + 7
    secs, nsecs = s0 + ns // 10**9, ns % 10**9
    qq = (0.0, 0.0, 0.0, 0.0) if k == 11 else tuple(q[k])  # an unset pose: all zeros
    lines.append(f"{secs}.{nsecs:09d},{k},{secs},{nsecs},map,{f(0.1 * k, 4)},{f(2 - 0.05 * k, 4)},1.5,"
                 + ",".join(f(v) for v in qq))
open(D + "ros1_bag2csv_pose.csv", "w").write("\n".join(lines) + "\n")

# 3. ROS 2 (rosbag2 export): header.stamp.sec + header.stamp.nanosec
n = 20
q = rots(n).as_quat()
lines = ["header.stamp.sec,header.stamp.nanosec,header.frame_id,orientation.x,orientation.y,orientation.z,orientation.w"]
for k in range(n):
    ns = 999_000_000 + 50_000_000 * k
    lines.append(f"{1700000000 + ns // 10**9},{ns % 10**9},base_link," + ",".join(f(v) for v in q[k]))
open(D + "ros2_imu_sec_nanosec.csv", "w").write("\n".join(lines) + "\n")

# 4. PX4 ulog2csv: log_0_vehicle_attitude_0.csv (timestamps in us since boot, q[0] = w)
n = 40
q = rots(n).as_quat(scalar_first=True)
lines = ["timestamp,timestamp_sample,q[0],q[1],q[2],q[3],delta_q_reset[0],delta_q_reset[1],delta_q_reset[2],"
         "delta_q_reset[3],quat_reset_counter"]
for k in range(n):
    ts = 23_456_789 + 4000 * k + int(rng.integers(0, 40))
    lines.append(f"{ts},{ts - 180 - int(rng.integers(0, 20))}," + ",".join(f"{v:.8f}" for v in q[k]) + ",0,0,0,0,0")
open(D + "px4_vehicle_attitude_0.csv", "w").write("\n".join(lines) + "\n")

# 5. Xsens DOT exports: the metadata block before the header differs between firmware versions
for name, block in (
    ("xsens_dot_fw1.6.csv", ["DeviceTag:,Xsens DOT", "Firmware Version:,1.6.0", "App Version:,2021.0.0",
                             "Sync Status:,Unsynced", "Filter Profile:,General",
                             "Measurement Mode:,Complete (Quaternion)"]),
    ("xsens_dot_fw2.0.csv", ["DeviceTag:,D4:22:CD:00:1B:0E", "Firmware Version:,2.0.2", "App Version:,2022.2.0",
                             "Sync Status:,Synced", "Filter Profile:,General", "Measurement Mode:,Complete (Quaternion)",
                             "StartTime:,2022-03-10 14:22:31.120", "\u00a9 Xsens Technologies B. V. 2005-2022", ""]),
):
    n = 30
    q = rots(n).as_quat(scalar_first=True)
    lines = block + ["PacketCounter,SampleTimeFine,Quat_W,Quat_X,Quat_Y,Quat_Z,FreeAcc_X,FreeAcc_Y,FreeAcc_Z,Status"]
    for k in range(n):
        lines.append(f"{k + 1},{3_000_000_000 + 16667 * k + (k % 3)}," + ",".join(f"{v:.6f}" for v in q[k])
                     + f",{rng.normal() * 0.01:.6f},{rng.normal() * 0.01:.6f},{rng.normal() * 0.01:.6f},0")
    open(D + name, "w", encoding="utf-8").write("\n".join(lines) + "\n")

# 6. Android Sensor Logger Orientation.csv (reversed quaternion order, yaw wrapping), cut off by a crash
n = 40
r = rots(n, yaw_speed=0.45)
q = r.as_quat()
ypr = r.as_euler("ZXY")  # made-up angles; the quaternion is what counts
lines = ["time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw"]
t0 = 1698765432100000000
for k in range(n):
    t = t0 + 72_740_000 * k + int(rng.integers(0, 1000))
    yaw = ypr[k, 0]
    lines.append(f"{t},{(t - t0) / 1e9:.6f},{f(q[k,2])},{f(q[k,1])},{f(q[k,0])},{f(q[k,3])},"
                 f"{f(ypr[k,1])},{f(ypr[k,2])},{f(yaw)}")
lines.append(lines[-1][:23])  # the logger stopped mid-line
open(D + "sensorlogger_android_cutoff.csv", "w").write("\n".join(lines))  # no line end at the end

# 7. SensorLog (iOS CoreMotion): local time text with an offset, camelCase names with units
n = 30
r = rots(n)
q = r.as_quat()
lines = ["loggingTime(txt),loggingSample(N),motionTimestamp_sinceReboot(s),motionYaw(rad),motionRoll(rad),"
         "motionPitch(rad),motionQuaternionX(R),motionQuaternionY(R),motionQuaternionZ(R),motionQuaternionW(R)"]
for k in range(n):
    ms = 497 + 20 * k
    stamp = f"2019-02-13 15:43:{13 + ms // 1000:02d}.{ms % 1000:03d} +0100"
    ang = r[k].as_euler("ZXY")
    lines.append(f"{stamp},{k},{52731.1234 + 0.02 * k:.6f},{f(ang[0])},{f(ang[2])},{f(ang[1])},"
                 + ",".join(f(v) for v in q[k]))
open(D + "sensorlog_ios_coremotion.csv", "w").write("\n".join(lines) + "\n")

# 8. A CSV saved for Excel: 'sep=;' line, semicolons
lines = ["sep=;", "t;qw;qx;qy;qz"]
q = rots(8).as_quat(scalar_first=True)
for k in range(8):
    lines.append(f"{0.1 * k:.1f};" + ";".join(f(v) for v in q[k]))
open(D + "excel_sep_semicolon.csv", "w").write("\r\n".join(lines) + "\r\n")

# 9. TUM-VI / EuRoC mocap0/data.csv layout (header text with '#', units, spaces) with a dropped second
n = 40
q = rots(n).as_quat(scalar_first=True)
lines = ["#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"]
t0 = 1520530308199447626
for k in range(n):
    t = t0 + 8_333_333 * k + (1_000_000_000 if k >= 30 else 0)
    lines.append(f"{t},{0.9 + 0.001 * k:.6f},{-1.2:.6f},{1.1 + 0.002 * k:.6f}," + ",".join(f"{v:.6f}" for v in q[k]))
open(D + "tumvi_mocap0_gap.csv", "w").write("\n".join(lines) + "\n")

# 10. A VR headset pose log with ISO-8601 UTC times
n = 24
q = rots(n).as_quat()
lines = ["timestamp,head_pos_x,head_pos_y,head_pos_z,head_rot_x,head_rot_y,head_rot_z,head_rot_w,frame"]
for k in range(n):
    us = 11_111 * k
    lines.append(f"2023-05-01T10:00:{us // 10**6:02d}.{us % 10**6:06d}Z,0.01,1.62,-0.2," + ",".join(f(v) for v in q[k])
                 + f",{9000 + k}")
open(D + "vr_headset_pose_iso.csv", "w").write("\n".join(lines) + "\n")
