#!/usr/bin/python3
"""dsp_node against a real master (run by run_with_master.sh, which sets ROS_MASTER_URI on
127.0.0.1 and DSP_NODE). Publishes the shipped maps of tests/data as messages, sets start and goal,
and checks dsp/path and the service dsp/path_cost against the dsp command line's plan on the same
map (a fresh dsp::Planner), and the path's cost against a cost model written out here.

Environment: DSP_NODE (the node), DSP_CLI (the dsp program), DSP_TEST_DATA (tests/data).
"""
import hashlib
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import rospy
from geometry_msgs.msg import Point
from nav_msgs.msg import OccupancyGrid, Path
from std_msgs.msg import String

from dsp.srv import pathCost
from octomap_msgs.msg import Octomap

DATA = os.environ.get("DSP_TEST_DATA", "")
CLI = os.environ.get("DSP_CLI", "")
NODE = os.environ.get("DSP_NODE", "")
WAIT_S = 60.0

C_F, C_U, RISK = 1.0, 10000.0, 2  # the node's defaults (free_cost, unknown_value, risk)


# ---- maps ----------------------------------------------------------------------------------------

def read_pgm(path):
    """(width, height, maxval, pixels as a bytes object, rows from the top)."""
    with open(path, "rb") as f:
        raw = f.read()
    tokens, pos = [], 0
    while len(tokens) < 4:
        while raw[pos:pos + 1].isspace():
            pos += 1
        if raw[pos:pos + 1] == b"#":
            pos = raw.index(b"\n", pos) + 1
            continue
        end = pos
        while not raw[end:end + 1].isspace():
            end += 1
        tokens.append(raw[pos:end])
        pos = end
    assert tokens[0] == b"P5", tokens[0]
    w, h, maxval = int(tokens[1]), int(tokens[2]), int(tokens[3])
    return w, h, maxval, raw[pos + 1:pos + 1 + w * h]


def read_yaml(path):
    out = {}
    with open(path) as f:
        lines = f.read().splitlines()
    for line in lines:
        line = line.split("#")[0].strip()
        if ":" in line:
            k, v = line.split(":", 1)
            out[k.strip()] = v.strip()
    return out


class Grid:
    """A map_server map as nav_msgs/OccupancyGrid values (100 occupied, 0 free, -1 unknown), as
    map_server's trinary mode makes them."""

    def __init__(self, yaml_path):
        y = read_yaml(yaml_path)
        w, h, maxval, pixels = read_pgm(os.path.join(os.path.dirname(yaml_path), y["image"]))
        self.width, self.height = w, h
        self.resolution = float(y["resolution"])
        origin = [float(v) for v in y["origin"].strip("[]").split(",")]
        self.origin = origin[:2]
        occ, free = float(y["occupied_thresh"]), float(y["free_thresh"])
        negate = y.get("negate", "0") in ("1", "true")
        self.values = [0] * (w * h)
        for row in range(h):
            y_cell = h - 1 - row  # the image's top row is the grid's last row
            for x in range(w):
                v = pixels[row * w + x]
                p = v / maxval if negate else (maxval - v) / maxval
                self.values[x + w * y_cell] = 100 if p > occ else (0 if p < free else -1)

    def copy(self):
        g = Grid.__new__(Grid)
        g.__dict__ = dict(self.__dict__)
        g.values = list(self.values)
        return g

    def message(self, seq=0):
        m = OccupancyGrid()
        m.header.frame_id = "odom"
        m.header.seq = seq
        m.info.width, m.info.height, m.info.resolution = self.width, self.height, self.resolution
        m.info.origin.position.x, m.info.origin.position.y = self.origin
        m.info.origin.orientation.w = 1.0
        m.data = self.values
        return m

    def centre(self, c):
        return Point(self.origin[0] + (c[0] + 0.5) * self.resolution,
                     self.origin[1] + (c[1] + 0.5) * self.resolution, 0.0)

    def cell(self, p):
        return (int(math.floor((p.x - self.origin[0]) / self.resolution)),
                int(math.floor((p.y - self.origin[1]) / self.resolution)))

    def at(self, c):
        x, y = c
        if not (0 <= x < self.width and 0 <= y < self.height):
            return 100
        return self.values[x + self.width * y]

    def cost(self, c):
        """D*+'s C(v), released risk formula: C_f or C_u plus the largest C_u / (d^2 + 2) over
        occupied cells in the (2r+1)^2 window."""
        v = self.at(c)
        if v == 100:
            return math.inf
        risk = 0.0
        for dy in range(-RISK, RISK + 1):
            for dx in range(-RISK, RISK + 1):
                x, y = c[0] + dx, c[1] + dy
                if 0 <= x < self.width and 0 <= y < self.height and self.at((x, y)) == 100:
                    risk = max(risk, C_U / (dx * dx + dy * dy + 2))
        return (C_F if v == 0 else C_U) + risk

    def path_cost(self, cells):
        total = 0.0
        for a, b in zip(cells, cells[1:]):
            dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
            if max(dx, dy) != 1:
                return math.inf
            if 100 in (self.at(a), self.at(b), self.at((a[0], b[1])), self.at((b[0], a[1]))):
                return math.inf
            total += math.sqrt(dx + dy) * (self.cost(a) + self.cost(b)) / 2
        return total


def cli_plan(map_path, start, goal, updates=None, extra=()):
    """The dsp command line's plan (a fresh planner): the JSON of the last stage."""
    cmd = [CLI, "plan", "--map", map_path, "--start", ",".join(map(str, start)),
           "--goal", ",".join(map(str, goal)), "--output", "json"] + list(extra)
    if updates:
        cmd += ["--updates", updates, "--from-scratch"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=120).stdout
    return json.loads(out.strip().splitlines()[-1])


def bt_message(path):
    """An OctoMap .bt file as octomap_server would publish it: the node stream after the header's
    'data' line, the header's id and resolution."""
    with open(path, "rb") as f:
        raw = f.read()
    pos, tree_id, res = 0, "OcTree", 0.0
    while True:
        end = raw.index(b"\n", pos)
        words = raw[pos:end].split()
        pos = end + 1
        if words and words[0] == b"id":
            tree_id = words[1].decode()
        elif words and words[0] == b"res":
            res = float(words[1])
        elif words and words[0] == b"data":
            break
    m = Octomap()
    m.header.frame_id = "odom"
    m.binary, m.id, m.resolution = True, tree_id, res
    # int8[] data: rospy wants a sequence of ints in [-128, 127]
    m.data = [b - 256 if b > 127 else b for b in raw[pos:]]
    return m


# ---- the node ------------------------------------------------------------------------------------

class NodeUnderTest:
    def __init__(self, params, launch=None):
        if launch:  # roslaunch dsp <file> arg:=value ...
            args = ["timeout", "300", "/usr/bin/roslaunch", "dsp", launch]
            args += ["%s:=%s" % kv for kv in params.items()]
        else:
            args = ["timeout", "300", NODE, "__name:=dsp"]
            args += ["_%s:=%s" % kv for kv in params.items()]
        self.log = tempfile.TemporaryFile(mode="w+")
        self.proc = subprocess.Popen(args, stdout=self.log, stderr=subprocess.STDOUT)

    def alive(self):
        return self.proc.poll() is None

    def output(self):
        self.log.seek(0)
        return self.log.read()

    def stop(self):
        if self.alive():
            self.proc.send_signal(signal.SIGINT)  # roslaunch shuts its nodes down on SIGINT
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


class Inbox:
    def __init__(self, topic, kind):
        self.cond = threading.Condition()
        self.messages = []
        self.sub = rospy.Subscriber(topic, kind, self._on)

    def _on(self, msg):
        with self.cond:
            self.messages.append(msg)
            self.cond.notify_all()

    def wait(self, pred, timeout=WAIT_S):
        """The first message (oldest first) satisfying pred, waiting up to timeout."""
        deadline = time.time() + timeout
        with self.cond:
            while True:
                for m in self.messages:
                    if pred(m):
                        return m
                left = deadline - time.time()
                if left <= 0:
                    return None
                self.cond.wait(left)

    def count(self):
        with self.cond:
            return len(self.messages)


def path_cells(grid, path):
    return [grid.cell(p.pose.position) for p in path.poses]


class Base(unittest.TestCase):
    params = {}
    launch = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node("dsp_node_test", anonymous=True, disable_signals=True)
        cls.node = NodeUnderTest(cls.params, cls.launch)
        cls.paths = Inbox("dsp/path", Path)
        cls.status = Inbox("dsp/status", String)
        cls.splines = Inbox("dsp/splinepath", Path)
        cls.start_pub = rospy.Publisher("dsp/set_start", Point, queue_size=10, latch=True)
        cls.goal_pub = rospy.Publisher("dsp/set_goal", Point, queue_size=10, latch=True)
        rospy.wait_for_service("dsp/path_cost", timeout=WAIT_S)
        cls.path_cost = rospy.ServiceProxy("dsp/path_cost", pathCost)

    @classmethod
    def tearDownClass(cls):
        alive = cls.node.alive()
        cls.node.stop()
        sys.stderr.write("---- dsp_node's output ----\n" + cls.node.output())
        assert alive, "dsp_node died"

    def wait_logged(self, words, timeout=WAIT_S):
        """Waits until the node's output (its warnings go to stderr, unbuffered) has `words`."""
        deadline = time.time() + timeout
        while words not in self.node.output() and time.time() < deadline:
            time.sleep(0.1)
        self.assertIn(words, self.node.output())

    def wait_connected(self, pub):
        deadline = time.time() + WAIT_S
        while pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)
        self.assertGreater(pub.get_num_connections(), 0, "dsp_node did not subscribe")


class Messages(unittest.TestCase):
    def test_octomap_md5_is_upstreams(self):
        self.assertEqual(Octomap._md5sum, "9a45536b45c5e409cd49f04bb2d9999f")

    def test_path_cost_md5_follows_from_the_released_definition(self):
        # ROS's MD5 of a service: of the request's and the response's MD5 texts (one 'type name'
        # line per field, message types replaced by their MD5 sums), concatenated.
        from geometry_msgs.msg import Point as P
        request = "%s start\n%s stop" % (P._md5sum, P._md5sum)
        response = "float64 cost\n%s path" % Path._md5sum
        self.assertEqual(pathCost._md5sum, hashlib.md5((request + response).encode()).hexdigest())
        self.assertEqual(pathCost._type, "dsp/pathCost")


class Grid2D(Base):
    params = {"use_3d": "false", "map_topic": "/map", "update_rate": "0.5"}
    yaml = os.path.join(DATA, "rosmap", "depot.yaml")

    def test_paths_replans_service_and_bad_input(self):
        grid = Grid(self.yaml)
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        self.wait_connected(map_pub)
        map_pub.publish(grid.message(1))
        start, goal = (20, 20), (580, 280)
        self.wait_connected(self.goal_pub)
        self.wait_connected(self.start_pub)
        self.start_pub.publish(grid.centre(start))
        self.goal_pub.publish(grid.centre(goal))

        # 1. The path equals the library's plan on the same map (equal cost).
        first = self.paths.wait(lambda m: len(m.poses) > 0)
        self.assertIsNotNone(first, "no path on dsp/path")
        self.assertEqual(first.header.frame_id, "odom")
        cells = path_cells(grid, first)
        self.assertEqual(cells[0], start)
        self.assertEqual(cells[-1], goal)
        oracle = cli_plan(self.yaml, start, goal)
        self.assertEqual(oracle["status"], "ok")
        self.assertAlmostEqual(grid.path_cost(cells), oracle["cost"], delta=1e-6 * oracle["cost"])
        ok = self.status.wait(lambda m: m.data.startswith("ok"))
        self.assertIsNotNone(ok)
        # dsp/splinepath: the smoothed path (a curve by default), start to goal, obstacle-free
        # at its samples, shorter than the grid path.
        spline = self.splines.wait(lambda m: len(m.poses) > 0)
        self.assertIsNotNone(spline, "nothing on dsp/splinepath")
        ends = [spline.poses[0].pose.position, spline.poses[-1].pose.position]
        for p, c in zip(ends, (start, goal)):
            want = grid.centre(c)
            self.assertAlmostEqual(p.x, want.x, delta=1e-6)
            self.assertAlmostEqual(p.y, want.y, delta=1e-6)
        pts = [p.pose.position for p in spline.poses]
        self.assertTrue(all(grid.at(grid.cell(p)) != 100 for p in pts))
        length = lambda ps: sum(math.hypot(a.x - b.x, a.y - b.y) for a, b in zip(ps, ps[1:]))
        self.assertLess(length(pts), length([p.pose.position for p in first.poses]))

        # 2. An obstacle on the path: the new path avoids it and costs what a fresh plan costs.
        mid = cells[len(cells) // 2]
        changed = grid.copy()
        block = [(mid[0] + dx, mid[1] + dy) for dx in range(-4, 5) for dy in range(-4, 5)]
        for c in block:
            changed.values[c[0] + changed.width * c[1]] = 100
        n_before = self.paths.count()
        map_pub.publish(changed.message(2))
        second = self.paths.wait(lambda m: len(m.poses) > 0 and path_cells(grid, m) != cells)
        self.assertIsNotNone(second, "no new path after the obstacle")
        cells2 = path_cells(grid, second)
        self.assertFalse(set(cells2) & set(block), "the new path crosses the obstacle")
        with tempfile.NamedTemporaryFile("w", suffix=".updates", delete=False) as f:
            f.write("".join("%d %d occupied\n" % c for c in block))
        fresh = cli_plan(self.yaml, start, goal, updates=f.name)
        os.unlink(f.name)
        self.assertEqual(fresh["status"], "ok")
        self.assertAlmostEqual(changed.path_cost(cells2), fresh["cost"], delta=1e-6 * fresh["cost"])
        self.assertGreater(self.paths.count(), n_before)

        # 3. The service returns the same cost (and a path from start to goal).
        res = self.path_cost(grid.centre(start), grid.centre(goal))
        self.assertAlmostEqual(res.cost, fresh["cost"], delta=1e-6 * fresh["cost"])
        self.assertEqual(path_cells(grid, res.path)[0], start)
        self.assertEqual(path_cells(grid, res.path)[-1], goal)

        # 4. Bad messages are survived and change nothing: a data size that does not match
        # info, a goal too far outside the map to grow it to (a goal past its edge grows it), a
        # goal in an obstacle, a start too far outside.
        # Each one is sent after the node has logged the one before (the node keeps only the
        # newest goal of those waiting, by design).
        published = self.paths.count()
        bad = changed.message(3)
        bad.data = bad.data[:-7]
        map_pub.publish(bad)
        self.wait_logged("data holds")
        self.goal_pub.publish(Point(-1e9, 5.0, 0.0))
        self.wait_logged("goal (-1000000000.000, 5.000, 0.000) is outside the map")
        self.goal_pub.publish(grid.centre(block[40]))
        self.wait_logged("occupied cell")
        self.start_pub.publish(Point(1e9, 0.0, 0.0))
        self.wait_logged("start (1000000000.000, 0.000, 0.000) is outside the map")
        time.sleep(1.0)  # two timer ticks
        self.assertTrue(self.node.alive())
        self.assertEqual(self.paths.count(), published, "a bad message changed the path")
        res2 = self.path_cost(grid.centre(start), grid.centre(goal))
        self.assertAlmostEqual(res2.cost, fresh["cost"], delta=1e-6 * fresh["cost"])
        with self.assertRaises(rospy.ServiceException):
            self.path_cost(Point(-1e9, 0.0, 0.0), grid.centre(goal))


class Launch2D(Grid2D):
    """The same checks with the node started by ros/dsp/launch/dsp_2d.launch (pkg="dsp"
    type="dsp_node", the released parameter names)."""
    params = {"map_topic": "/map", "update_rate": "0.5"}
    launch = "dsp_2d.launch"


class Radius2D(Base):
    """robot_radius: the node plans for a robot of that radius (the CLI's --robot-radius), and a
    start within it of an obstacle gets its own status and no path."""
    params = {"use_3d": "false", "map_topic": "/map", "update_rate": "0.5", "robot_radius": "0.15"}
    yaml = os.path.join(DATA, "rosmap", "depot.yaml")

    def test_the_radius_reaches_the_planner_and_a_start_too_close_is_reported(self):
        grid = Grid(self.yaml)
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        self.wait_connected(map_pub)
        map_pub.publish(grid.message(1))
        start, goal = (20, 20), (580, 280)
        self.wait_connected(self.goal_pub)
        self.wait_connected(self.start_pub)
        self.start_pub.publish(grid.centre(start))
        self.goal_pub.publish(grid.centre(goal))
        first = self.paths.wait(lambda m: len(m.poses) > 0)
        self.assertIsNotNone(first, "no path on dsp/path")
        oracle = cli_plan(self.yaml, start, goal, extra=["--robot-radius", "0.15"])
        self.assertEqual(oracle["status"], "ok")
        # Its cost is the CLI's on the same map (the service plans on the node's planner), and
        # no cell of it lies within 0.15 m (3 cells) of an obstacle.
        res = self.path_cost(grid.centre(start), grid.centre(goal))
        self.assertAlmostEqual(res.cost, oracle["cost"], delta=1e-6 * oracle["cost"])
        for c in path_cells(grid, first):
            for dy in range(-3, 4):
                for dx in range(-3, 4):
                    if dx * dx + dy * dy <= 9:
                        self.assertNotEqual(grid.at((c[0] + dx, c[1] + dy)), 100, c)
        # A free cell two cells (0.1 m) from an obstacle: within the radius.
        near = None
        for y in range(2, grid.height - 2):
            for x in range(2, grid.width - 2):
                if grid.at((x, y)) == 0 and grid.at((x + 2, y)) == 100 and all(
                        grid.at((x + dx, y + dy)) != 100
                        for dx in (-1, 0, 1) for dy in (-1, 0, 1)):
                    near = (x, y)
                    break
            if near:
                break
        self.assertIsNotNone(near)
        n_paths = self.paths.count()
        self.start_pub.publish(grid.centre(near))
        said = self.status.wait(lambda m: "start_in_clearance" in m.data)
        self.assertIsNotNone(said, "no start_in_clearance on dsp/status")
        self.assertIn("0.1 m from the nearest obstacle", said.data)
        # (dsp/status lines are also logged, at info level.)
        # The path is withdrawn: an empty path after the one planned before.
        deadline = time.time() + WAIT_S
        while time.time() < deadline and self.paths.count() <= n_paths:
            time.sleep(0.05)
        self.assertGreater(self.paths.count(), n_paths, "the old path was not withdrawn")
        self.assertEqual(len(self.paths.messages[-1].poses), 0)


class Odom2D(Base):
    """use_gazebo_odom: the start follows nav_msgs/Odometry on odom_topic (the search is kept:
    Planner::set_start)."""
    params = {"use_3d": "false", "map_topic": "/map", "use_gazebo_odom": "true",
              "odom_topic": "/robot/odom", "update_rate": "0"}
    yaml = os.path.join(DATA, "rosmap", "turtlebot3_world.yaml")

    def test_start_follows_odometry(self):
        from nav_msgs.msg import Odometry
        grid = Grid(self.yaml)
        map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
        odom_pub = rospy.Publisher("/robot/odom", Odometry, queue_size=1, latch=True)
        self.wait_connected(map_pub)
        self.wait_connected(odom_pub)
        map_pub.publish(grid.message(1))
        start, goal = (160, 190), (240, 210)
        self.wait_connected(self.goal_pub)
        self.goal_pub.publish(grid.centre(goal))
        for s in (start, (170, 192)):
            odom = Odometry()
            odom.header.frame_id = "odom"
            odom.pose.pose.position = grid.centre(s)
            odom.pose.pose.orientation.w = 1.0
            odom_pub.publish(odom)
            path = self.paths.wait(lambda m: len(m.poses) > 0
                                   and path_cells(grid, m)[0] == s)
            self.assertIsNotNone(path, "no path from the odometry's position %s" % (s,))
            cells = path_cells(grid, path)
            self.assertEqual(cells[-1], goal)
            oracle = cli_plan(self.yaml, s, goal)
            self.assertAlmostEqual(grid.path_cost(cells), oracle["cost"],
                                   delta=1e-6 * oracle["cost"])


class Octomap3D(Base):
    params = {}  # the released defaults: use_3d true, map_topic octomap_full
    bt = os.path.join(DATA, "octomap", "geb079.bt")

    def test_octomap_message_gives_the_librarys_path(self):
        msg = bt_message(self.bt)
        pub = rospy.Publisher("octomap_full", Octomap, queue_size=1, latch=True)
        self.wait_connected(pub)
        pub.publish(msg)
        # geb079: origin (-8, -7.52, -0.32), 0.08 m (dsp info); the replan regression's query.
        origin, res = (-8.0, -7.52, -0.32), 0.08
        start, goal = (380, 30, 9), (191, 44, 9)
        centre = lambda c: Point(*[o + (i + 0.5) * res for o, i in zip(origin, c)])
        self.wait_connected(self.goal_pub)
        self.wait_connected(self.start_pub)
        self.start_pub.publish(centre(start))
        self.goal_pub.publish(centre(goal))
        path = self.paths.wait(lambda m: len(m.poses) > 0)
        self.assertIsNotNone(path, "no path on dsp/path")
        cell = lambda p: tuple(int(math.floor((v - o) / res))
                               for v, o in zip((p.x, p.y, p.z), origin))
        cells = [cell(p.pose.position) for p in path.poses]
        self.assertEqual(cells[0], start)
        self.assertEqual(cells[-1], goal)
        oracle = cli_plan(self.bt, start, goal)
        self.assertEqual(oracle["status"], "ok")
        self.assertEqual([list(c) for c in cells], oracle["cells"])
        res_ = self.path_cost(centre(start), centre(goal))
        self.assertAlmostEqual(res_.cost, oracle["cost"], delta=1e-6 * oracle["cost"])
        # A corrupt tree (the stream cut in half) is survived.
        n = self.paths.count()
        cut = bt_message(self.bt)
        cut.data = cut.data[: len(cut.data) // 2]
        pub.publish(cut)
        self.wait_logged("map ignored: octomap message")
        time.sleep(1.5)
        self.assertTrue(self.node.alive())
        self.assertEqual(self.paths.count(), n)


if __name__ == "__main__":
    unittest.main()
