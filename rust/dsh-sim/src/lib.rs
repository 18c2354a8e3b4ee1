//! Pioneer world simulator: ARIA maps, differential drive, sonar, laser, bumpers, odometry, camera.
