#!/usr/bin/python3
"""Peak memory of dsp_node on an OctoMap against `dsp plan` on the same map (the node's memory
target: within 20%). Run by hand, against a master of its own:

  ros/dsp/test/run_with_master.sh build/ros/devel /usr/bin/python3 ros/dsp/test/node_memory.py \
      build/dsp octomap/freiburg1_360.bt 18,142,139 240,301,76

The node gets the map as a message twice (the second time it diffs it against the first, as it
does for every map after the first), a start and a goal, and plans; its peak RSS (VmHWM) is read
from /proc. `dsp plan` plans the same query on the file; its peak RSS from /usr/bin/time.
"""
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import node_test as nt  # noqa: E402
import rospy  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from octomap_msgs.msg import Octomap  # noqa: E402


def vm_hwm_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def node_pid(wrapper_pid):
    """dsp_node's pid: the child of the `timeout` wrapper."""
    with open("/proc/%d/task/%d/children" % (wrapper_pid, wrapper_pid)) as f:
        return int(f.read().split()[0])


def main():
    cli, rel, start, goal = sys.argv[1:5]
    data = os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "data")
    bt = os.path.join(data, rel)
    s = tuple(int(v) for v in start.split(","))
    g = tuple(int(v) for v in goal.split(","))
    info = subprocess.run([cli, "info", "--map", bt], capture_output=True, text=True).stdout
    # "... resolution R m, origin (x, y, z) m"
    res = float(info.split("resolution ")[1].split(" ")[0])
    origin = [float(v) for v in info.split("origin (")[1].split(")")[0].split(",")]
    centre = lambda c: nt.Point(*[o + (i + 0.5) * res for o, i in zip(origin, c)])

    rospy.init_node("dsp_memory", anonymous=True, disable_signals=True)
    node = nt.NodeUnderTest({})
    time.sleep(1.0)
    pid = node_pid(node.proc.pid)
    paths = nt.Inbox("dsp/path", Path)
    msg = nt.bt_message(bt)
    pub = rospy.Publisher("octomap_full", Octomap, queue_size=1, latch=True)
    start_pub = rospy.Publisher("dsp/set_start", nt.Point, queue_size=1, latch=True)
    goal_pub = rospy.Publisher("dsp/set_goal", nt.Point, queue_size=1, latch=True)
    while pub.get_num_connections() == 0:
        time.sleep(0.05)
    pub.publish(msg)
    start_pub.publish(centre(s))
    goal_pub.publish(centre(g))
    t0 = time.time()
    path = paths.wait(lambda m: len(m.poses) > 0, timeout=300)
    first_s = time.time() - t0
    assert path is not None, node.output()
    msg.header.seq += 1
    pub.publish(msg)
    time.sleep(8.0)  # the second message: decoded and diffed
    node_mb = vm_hwm_mb(pid)
    node.stop()

    t0 = time.time()
    out = subprocess.run(["/usr/bin/time", "-f", "maxrss_kb %M", cli, "plan", "--map", bt,
                          "--start", start, "--goal", goal],
                         capture_output=True, text=True, timeout=600)
    plan_s = time.time() - t0
    plan_mb = int(out.stderr.split("maxrss_kb ")[1].split()[0]) / 1024.0
    print("dsp plan: %s" % out.stdout.strip().splitlines()[0])
    print("peak RSS: dsp_node %.1f MB (first path after %.1f s, then the map again), "
          "dsp plan %.1f MB (%.1f s); ratio %.3f (target <= 1.2)"
          % (node_mb, first_s, plan_mb, plan_s, node_mb / plan_mb))


if __name__ == "__main__":
    main()
