"""The paper's two socket servers in front of the simulator or a real robot, started from
Python: the robot server (otos, TCP 3000) and the camera server (oculo, TCP 3001), with the
JDE message protocols, and the simulator's Pioneer port (P2OS, TCP 8101) they read.

    from dsh import servers
    from dsh.robot import open_robot

    with servers.serve_all(sim_port=0, robot_port=0, camera_port=0) as served:
        host, port = served.addresses["robot"]
        robot = open_robot(f"otos://{host}:{port}")

Everything binds 127.0.0.1 unless ``bind`` says otherwise. ``dsh serve`` runs the same from
the command line; docs/servers.md has the protocols.
"""

from dsh._core import PioneerPort, Servers, serve_all, serve_camera, serve_robot

__all__ = ["PioneerPort", "Servers", "serve_all", "serve_camera", "serve_robot"]
