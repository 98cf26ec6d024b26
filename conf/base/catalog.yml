# Every avatar is its own namespace: "{avatar}.<dataset>" resolves through these factories,
# so one avatar or a hundred run through the same pipeline definition.
#
# Every path starts at the data root: `data_root` in conf/*/globals.yml (default `data`), or per run
# `kedro run --params data_root=/shared/faceparts` (or an fsspec URL such as s3://bucket/faceparts with
# s3fs installed). On a Dask cluster the workers load and save through these paths, so the root must
# be one that every worker sees (a shared folder, an object store), not a relative local path.
_root: ${runtime_params:data_root,${globals:data_root}}

"{avatar}.point_cloud":
  type: faceparts_pipeline.datasets.AvatarPLYDataset
  filepath: ${_root}/01_raw/avatars/{avatar}/point_cloud.ply
  lam_clip: ${globals:lam.clip,null}  # LAM avatars (a *.zip with skin.glb + offset.ply) when there is no PLY
  lam_timesteps: ${globals:lam.timesteps,20}

"{avatar}.rig":  # rig.npz, else flame_param.npz posed with your FLAME model, else a LAM avatar, else none (plain 3DGS)
  type: faceparts_pipeline.datasets.RigDataset
  filepath: ${_root}/01_raw/avatars/{avatar}/rig.npz
  flame_model: ${globals:flame.model}
  flame_masks: ${globals:flame.masks}
  lam_clip: ${globals:lam.clip,null}
  lam_timesteps: ${globals:lam.timesteps,20}

"{avatar}.lam_source":  # the LAM archive the avatar was read from (None for other avatars): edits go back into it
  type: faceparts_pipeline.datasets.LamSourceDataset
  filepath: ${_root}/01_raw/avatars/{avatar}

"{avatar}.ground_truth":
  type: pandas.ParquetDataset
  filepath: ${_root}/01_raw/avatars/{avatar}/ground_truth.parquet

"{avatar}.contact_sheet":
  type: faceparts_pipeline.datasets.ImageDataset
  filepath: ${_root}/08_reporting/{avatar}/contact_sheet.png

"{avatar}.part_sheet":
  type: faceparts_pipeline.datasets.ImageDataset
  filepath: ${_root}/08_reporting/{avatar}/ground_truth_parts.png

"{avatar}.animation":
  type: faceparts_pipeline.datasets.AnimationDataset
  filepath: ${_root}/08_reporting/{avatar}/animation.gif
  fps: 8

# --- segment -------------------------------------------------------------------------------
"{avatar}.regions":  # one face region per rig face (per Gaussian for a plain capture): the rig's own, else landmarks
  type: pandas.ParquetDataset
  filepath: ${_root}/03_primary/{avatar}/regions.parquet
  versioned: true

"{avatar}.gaussian_regions":  # the region of every Gaussian (by position where it lies far from its face)
  type: pandas.ParquetDataset
  filepath: ${_root}/03_primary/{avatar}/gaussian_regions.parquet
  versioned: true

"{avatar}.regions_sheet":
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  artifact_path: "{avatar}"
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/{avatar}/regions.png

"{avatar}.region_scores":  # landmark regions against the rig's own (demo heads, FLAME masks): IoU per region
  type: json.JSONDataset
  filepath: ${_root}/08_reporting/{avatar}/region_scores.json

"{avatar}.global_gaussians":
  type: pandas.ParquetDataset
  filepath: ${_root}/02_intermediate/{avatar}/global_gaussians.parquet

"{avatar}.features":
  type: pandas.ParquetDataset
  filepath: ${_root}/04_feature/{avatar}/features.parquet

"{avatar}.disentangler":
  type: faceparts_pipeline.datasets.TorchModelDataset
  filepath: ${_root}/06_models/{avatar}/disentangler.pt
  versioned: true

"{avatar}.training_history":
  type: pandas.ParquetDataset
  filepath: ${_root}/06_models/{avatar}/training_history.parquet
  versioned: true

"{avatar}.channels":
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/{avatar}/channels.parquet
  versioned: true

"{avatar}.clusters":
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/{avatar}/clusters.parquet
  versioned: true

"{avatar}.segments":
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/{avatar}/segments.parquet
  versioned: true

"{avatar}.segment_gaussians":
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/{avatar}/segment_gaussians.parquet
  versioned: true

"{avatar}.segment_plys":
  type: partitions.PartitionedDataset
  path: ${_root}/07_model_output/{avatar}/segments
  dataset: faceparts_pipeline.datasets.AvatarPLYDataset
  filename_suffix: .ply

"{avatar}.segmentation_scores":
  type: json.JSONDataset
  filepath: ${_root}/08_reporting/{avatar}/segmentation_scores.json

"{avatar}.segment_sheet":
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  artifact_path: "{avatar}"
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/{avatar}/segments.png

"{avatar}.segment_metrics":
  type: kedro_mlflow.io.metrics.MlflowMetricsHistoryDataset
  prefix: "{avatar}"

# --- swap: one task per target avatar ("<target>.transfer_onto"), so every output is per target;
# all targets share the folders, partitioned by transfer name (<source>__<segments>__<target>). Model
# outputs carry a version folder (<transfer>/<file>/<version>/<file>, Kedro's versioned layout); pictures
# and checks one folder per run (<transfer>/<version>/<file>, the same version), so reruns keep earlier ones
"{avatar}.swap_point_clouds":  # the edited avatars, GaussianAvatars format: segment them like any avatar
  type: partitions.PartitionedDataset
  path: ${_root}/07_model_output/swaps
  dataset: faceparts_pipeline.datasets.AvatarPLYDataset
  filename_suffix: /point_cloud.ply

"{avatar}.swap_rigs":
  type: partitions.PartitionedDataset
  path: ${_root}/07_model_output/swaps
  dataset: faceparts_pipeline.datasets.RigDataset
  filename_suffix: /rig.npz

"{avatar}.swap_global_plys":  # standard 3DGS at swap.timestep, for splat viewers
  type: partitions.PartitionedDataset
  path: ${_root}/07_model_output/swaps
  dataset: faceparts_pipeline.datasets.AvatarPLYDataset
  filename_suffix: /global.ply

"{avatar}.swap_lam_archives":  # edited LAM avatars as LAM archives (only where the target is one): LAM's renderer animates them
  type: partitions.PartitionedDataset
  path: ${_root}/07_model_output/swaps
  dataset: faceparts_pipeline.datasets.LamArchiveDataset
  filename_suffix: /lam.zip

"{avatar}.swap_changes":
  type: partitions.PartitionedDataset
  path: ${_root}/07_model_output/swaps
  dataset: pandas.ParquetDataset
  filename_suffix: /changes.parquet

"{avatar}.swap_checks":
  type: partitions.PartitionedDataset
  path: ${_root}/08_reporting/swaps
  dataset: json.JSONDataset
  filename_suffix: /ground_truth_check.json

"{avatar}.swap_sheets":
  type: partitions.PartitionedDataset
  path: ${_root}/08_reporting/swaps
  dataset: faceparts_pipeline.datasets.ImageDataset
  filename_suffix: /before_after.png

"{avatar}.swap_animations":
  type: partitions.PartitionedDataset
  path: ${_root}/08_reporting/swaps
  dataset: faceparts_pipeline.datasets.AnimationDataset
  filename_suffix: /animation.gif

# An edited avatar is an avatar like any other: list "swap_<transfer>" under `avatars` to segment
# (or evaluate) it; these more specific patterns win over "{avatar}.point_cloud" / "{avatar}.rig".
"swap_{transfer}.point_cloud":
  type: faceparts_pipeline.datasets.AvatarPLYDataset
  filepath: ${_root}/07_model_output/swaps/{transfer}/point_cloud.ply
  versioned: true

"swap_{transfer}.rig":
  type: faceparts_pipeline.datasets.RigDataset
  filepath: ${_root}/07_model_output/swaps/{transfer}/rig.npz
  versioned: true

# --- sweep ---------------------------------------------------------------------------------
"{avatar}.sweep_cells":
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/{avatar}/sweep_cells.parquet
  versioned: true

"{avatar}.sweep_sheet":
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  artifact_path: "{avatar}"
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/{avatar}/sweep_segments_by_k.png

sweep_summary:
  type: pandas.ParquetDataset
  filepath: ${_root}/08_reporting/sweep/summary.parquet
  versioned: true

sweep_summary_csv:  # the same table, readable in the MLflow UI's artifact view
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  dataset:
    type: pandas.CSVDataset
    filepath: ${_root}/08_reporting/sweep/summary.csv

sweep_plot_k:
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/sweep/metrics_vs_k.png

sweep_plot_eps:
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/sweep/metrics_vs_eps.png

sweep_plot_variants:
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/sweep/metrics_by_variant.png

sweep_table:  # each avatar's best cell per clustering variant, with its per-part IoU
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  dataset:
    type: text.TextDataset
    filepath: ${_root}/08_reporting/sweep/best_by_variant.md

# --- testbed: facial-hair styles grown on heads (each variant an avatar "<head>__<style>[_<colour>]" written
# through the "{avatar}.point_cloud" / ".rig" / ".ground_truth" patterns above, under 01_raw/avatars/)
"{avatar}.face_landmarks":  # MediaPipe's 478 landmarks lifted onto the neutral head: where the styles are placed
  type: pandas.ParquetDataset
  filepath: ${_root}/02_intermediate/{avatar}/face_landmarks.parquet

testbed_sheet:
  type: faceparts_pipeline.datasets.ImageDataset
  filepath: ${_root}/08_reporting/testbed/catalogue.png

testbed_catalogue:  # variant -> head, style, colour, seed, changed Gaussians per label, parts of its truth
  type: json.JSONDataset
  filepath: ${_root}/08_reporting/testbed/catalogue.json
  save_args: {indent: 1, sort_keys: true}

# --- evaluate (paper Table 1): renders of this run, readings and scores versioned -------------
evaluation_plan:
  type: json.JSONDataset
  filepath: ${_root}/08_reporting/evaluation/plan.json

"{avatar}.evaluation_renders":  # one folder per target: original/<avatar>/t<t>_<view>.png, edited/<pair>/t<t>_<view>.png
  type: faceparts_pipeline.datasets.partitions.MaybeEmptyPartitionedDataset
  path: ${_root}/07_model_output/evaluation/renders/{avatar}
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    save_args: {compress_level: 1}  # read back at once by read_faces: 3x faster to write than level 6
  filename_suffix: .png
  overwrite: true  # the set of this run only: stale pairs must not be read back

"{avatar}.evaluation_readings":  # the face models' readings of one target's renders
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/evaluation/{avatar}/readings.parquet
  versioned: true

evaluation_readings:  # every target's readings, one row per render: identity, blendshapes, pose, Inception features
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/evaluation/readings.parquet
  versioned: true

evaluation_models:  # which model produced which metric (they are not the paper's)
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  artifact_path: evaluation
  dataset:
    type: json.JSONDataset
    filepath: ${_root}/08_reporting/evaluation/models.json

evaluation_frames:  # one row per (pair, timestep, view): ID, AED, APD and what was detected
  type: pandas.ParquetDataset
  filepath: ${_root}/07_model_output/evaluation/frame_scores.parquet
  versioned: true

evaluation_table:
  type: pandas.ParquetDataset
  filepath: ${_root}/08_reporting/evaluation/table1.parquet
  versioned: true

evaluation_table_md:
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  artifact_path: evaluation
  dataset:
    type: text.TextDataset
    filepath: ${_root}/08_reporting/evaluation/table1.md

evaluation_metrics:
  type: kedro_mlflow.io.metrics.MlflowMetricsHistoryDataset
  prefix: evaluate

evaluation_sheet:
  type: kedro_mlflow.io.artifacts.MlflowArtifactDataset
  artifact_path: evaluation
  dataset:
    type: faceparts_pipeline.datasets.ImageDataset
    filepath: ${_root}/08_reporting/evaluation/originals_and_edits.png
