"""Tutorial, step 5: a sweep of seeded runs, judged by the true pose, and a parameter study."""

# --8<-- [start:one]
import dsh
from dsh.experiments import study, sweep

spec = sweep.RunSpec(map=None, index=0, seed=7, boxes=1)  # the built-in office, one box
result = sweep.run(spec)
print(result.result, f"{result.error:.2f} m from the goal, {result.sim_time:.0f} s simulated")
print("start", result.start, "goal", result.goal, "box at", result.boxes)
# --8<-- [end:one]
assert sweep.run(spec) == result  # a run is a pure function of its spec

# --8<-- [start:study]
distances = study.parse("followwall.distance=0.4,0.6")  # as dsh sweep --param takes it
settings = study.grid([distances])
specs = study.specs([None], runs=3, seed=7, boxes=1, settings=settings)
results = [sweep.run(s) for s in specs]
for group in study.groups(results):
    print(
        study.label(group.params),
        f"{group.reached}/{group.runs} reached,",
        f"median {group.median_time:.0f} s",
    )
# --8<-- [end:study]
assert len(results) == 6 and {r.params for r in results} == set(settings)

# --8<-- [start:typo]
try:
    study.check(["followwall.distnace"])
except dsh.UnknownParameterError as e:
    print(e)
# --8<-- [end:typo]
