"""The browser viewer (viser): the map, the robot and its sensors, and the live hierarchy.

view = dsh.viewer.View(runtime, robot)
print(view.url)                              # http://127.0.0.1:8080
runtime.run(60, until=view.until)            # paced for a human under the virtual clock
view.close()
"""

from dsh.viewer.pacing import Pacer
from dsh.viewer.view import View

__all__ = ["Pacer", "View"]
