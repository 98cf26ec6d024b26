# Every avatar is its own namespace: "{avatar}.<dataset>" resolves through these factories,
# so one avatar or a hundred run through the same pipeline definition.

"{avatar}.point_cloud":
  type: faceparts_pipeline.datasets.AvatarPLYDataset
  filepath: data/01_raw/avatars/{avatar}/point_cloud.ply

"{avatar}.rig":
  type: faceparts_pipeline.datasets.RigDataset
  filepath: data/01_raw/avatars/{avatar}/rig.npz

"{avatar}.ground_truth":
  type: pandas.ParquetDataset
  filepath: data/01_raw/avatars/{avatar}/ground_truth.parquet

"{avatar}.contact_sheet":
  type: faceparts_pipeline.datasets.ImageDataset
  filepath: data/08_reporting/{avatar}/contact_sheet.png

"{avatar}.part_sheet":
  type: faceparts_pipeline.datasets.ImageDataset
  filepath: data/08_reporting/{avatar}/ground_truth_parts.png

"{avatar}.animation":
  type: faceparts_pipeline.datasets.AnimationDataset
  filepath: data/08_reporting/{avatar}/animation.gif
  fps: 8
