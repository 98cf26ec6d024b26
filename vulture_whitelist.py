"""Names vulture reports as unused that stay, each with why (`make lint` runs vulture over src/ and this file).

Vulture sees only Python calls; these are called by Kedro, Dask, viser or the catalog's YAML, or by the
tests and benchmarks, which vulture does not read.
"""

from vulture.whitelist_utils import Whitelist

_ = Whitelist()

# Kedro calls these by name: the hook specs (hooks.py), the settings module and the pipeline registry
_.before_pipeline_run  # kedro hook spec
_.run_params  # a kedro hook spec argument: the name is the spec's
_.after_node_run  # kedro hook spec
_.after_context_created  # kedro hook spec
_.CONFIG_LOADER_CLASS  # kedro settings
_.CONFIG_LOADER_ARGS  # kedro settings
_.HOOKS  # kedro settings
_.DISABLE_HOOKS_FOR_PLUGINS  # kedro settings
_.register_pipelines  # kedro's pipeline registry entry point

# named by type in conf/base/catalog.yml
_.MaybeEmptyPartitionedDataset

# Dask and Kedro runner APIs (runners/dask_runner.py): a worker plugin's setup(worker), AbstractRunner's
# _get_executor(max_workers) and _run
_.setup
_.worker
_._get_executor
_.max_workers
_._run
_.task_stream  # DaskRunner: the last run's tasks; tests/runners/dask_cases.py checks where each ran

# viser GUI handles (viewer/app.py): assigning these properties updates the page
_.content
_.disabled
_.fov
_.icon

# used by tests/ and benchmarks/ only
_.node_name_of  # runners/dask_runner.py: tests/runners/dask_cases.py reads the node of each task key with it
_.variant_ids  # pipelines/testbed/pipeline.py: tests/testbed/test_catalogue.py checks conf/testbed's avatar list with it
_.chromium_page  # viewer/browser.py: the browser test and benchmarks/viewer.py drive the viewer with it
_.open_viewer  # the same
_.select_option  # the same
_.epoch_seconds  # TrainingResult: benchmarks/hashgrid.py and benchmarks/pipeline.py report it
_.stopped_early  # TrainingResult: tests/segment/test_training_stop.py checks the early stop with it
_.face_region_labels  # Rig: tests/regions/test_regions.py scores regions with it
_.rig_with_avatar_regions  # pipelines/segment/region_nodes.py: tests/regions/test_regions.py builds rigs with it

# unused, in regions/, which the segmentation work in progress is changing: left for that change to drop or use
_.faces_of  # regions/find.py, RegionResult.faces_of
_.outline_of  # regions/grow.py
_.inside_outline  # regions/grow.py
_._interp_line  # regions/grow.py

# used by a framework, not by a call vulture can see
_.export  # cli.py: the `faceparts-pipeline export` click command, registered by its decorator
_.compress_type  # lam/export.py: zipfile reads the ZipInfo's compression from it

# the formats' writers that only tests call so far (tests/formats/ checks that each reads back as written)
_.write_flame_params  # formats/flame_params.py: GaussianAvatars' flame_param.npz
_.write_clip  # formats/arkit_clip.py: ARKit clip JSON

# the settings mechanism's field kinds, read by tests/test_settings_defaults.py (code and YAML say the same)
_.is_code_only
_.is_run_list
