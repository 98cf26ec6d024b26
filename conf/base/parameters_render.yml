# Pictures written to data/08_reporting/. Views are orbit cameras (yaw, pitch in degrees).
render:
  image_size: 288
  distance: 0.75
  views:
    front: [0.0, 0.0]
    three_quarter: [40.0, 5.0]
    side: [90.0, 0.0]
  sheet_timesteps: 4      # spread over the rig's sequence
  animation:
    image_size: 256
    view: [25.0, 5.0]
    fps: 8
