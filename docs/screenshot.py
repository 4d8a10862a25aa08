"""Screenshot of a siloflow recording in its default layout, made with the real Rerun viewer
(rerun-sdk 0.36.3) and no screen: a headless viewer opens the .rrd, waits until its start-up
notices have faded, and saves the window.

    python3 docs/screenshot.py RECORDING.rrd OUT.png [--size 1600x900] [--wait 15]

Needs a Vulkan driver; without a GPU, Debian's mesa-vulkan-drivers (lavapipe) does."""
import argparse
import subprocess
import time

from rerun.experimental import ViewerClient

ap = argparse.ArgumentParser()
ap.add_argument("rrd")
ap.add_argument("out")
ap.add_argument("--size", default="1600x900", help="window size in points, WxH")
ap.add_argument("--wait", type=float, default=15.0, help="seconds before the screenshot")
ap.add_argument("--port", type=int, default=9877)
a = ap.parse_args()
viewer = subprocess.Popen(
    ["rerun", "--headless", "--window-size", a.size, "--port", str(a.port), a.rrd],
    stdout=subprocess.DEVNULL,
    stderr=subprocess.DEVNULL,
)
try:
    time.sleep(a.wait)
    ViewerClient.connect(f"rerun+http://127.0.0.1:{a.port}/proxy").save_screenshot(a.out)
    time.sleep(2.0)  # the viewer writes the file after the call returns
finally:
    viewer.terminate()
    viewer.wait()
print(a.out)
