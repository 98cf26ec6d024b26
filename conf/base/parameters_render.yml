# Pictures written to data/08_reporting/. Views are cameras around the head (yaw, pitch in degrees), placed
# from the avatar itself (render/framing.py): its head centre and size from the rig mesh, up / front below.
render:
  image_size: 288         # pixels of each view
  distance: 3.2           # camera distance in head sizes (crown to chin) from the head centre
  up: null                # the avatars' up axis, e.g. [0, -1, 0] for a y-down capture; null: +y (every rigged kind)
  front: null             # the direction the face looks; null: +z
  views:                  # name: [yaw, pitch]
    front: [0.0, 0.0]
    three_quarter: [40.0, 5.0]
    side: [90.0, 0.0]
  sheet_timesteps: 4      # spread over the rig's sequence
  animation:              # the animated GIFs (their frame rate: catalog.yml's `fps`)
    image_size: 256
    view: [25.0, 5.0]       # yaw, pitch
