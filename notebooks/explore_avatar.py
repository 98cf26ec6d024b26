# %% [markdown]
# Explore a demo avatar through the Kedro catalog (run inside `kedro jupyter` or as a script).

# %%
from pathlib import Path

from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project

from faceparts_pipeline.globalize import globalize

project = Path.cwd() if (Path.cwd() / "conf").exists() else Path.cwd().parent
bootstrap_project(project)
with KedroSession.create(project_path=project) as session:
    catalog = session.load_context().catalog
    table = catalog.load("demo_00.point_cloud")
    rig = catalog.load("demo_00.rig")
    truth = catalog.load("demo_00.ground_truth")

# %%
world = globalize(table, rig, rig.neutral_timestep)
print(table.attrs)
print(truth["part"].value_counts())
print(world[["x", "y", "z"]].describe())
