"""The controller as an FMU: build an FMI 2.0 co-simulation FMU of a design and fly it with fmpy.

aofc_rt.fmu.fmu compiles the design's generated C API with an FMI wrapper into a .fmu (a zip with
modelDescription.xml, the shared object and the design), which any FMI tool can import: Simulink,
Dymola, OpenModelica, or, here, fmpy. The FMU is the controller alone; this script is the master
that closes the loop, stepping the FMU and the R-50 plant (r50.Plant) in turn, as sim.run steps
aofc_rt.Controller and the plant, and so gives the same commands to the last bit.

Needs gcc and g++ (the FMU is compiled), Eigen's headers and fmpy (pip install fmpy).

Run: python examples/04_fmu.py
"""
import math
import os
import shutil
import sys
import tempfile

from aofc_rt import fmu, r50, sim

try:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
except ImportError:
    sys.exit("04_fmu.py needs fmpy: pip install fmpy")

if not (shutil.which(os.environ.get("CC", "gcc")) and shutil.which(os.environ.get("CXX", "g++"))):
    print("skipped: no C/C++ compiler (gcc, g++, or set CC and CXX)")
    sys.exit(0)

DEG = math.pi / 180
design = r50.paper_design()
duration = 6.0                      # the paper's first step and its return to 0

with tempfile.TemporaryDirectory(prefix="aofc_example_") as tmp:
    path = fmu.fmu(design, "r50", os.path.join(tmp, "r50.fmu"))      # about 5 s: a C++ compile
    md = read_model_description(path)
    print(f"built {os.path.basename(path)} ({os.path.getsize(path)} bytes): FMI {md.fmiVersion}, "
          f"step {md.defaultExperiment.stepSize} s, inputs "
          f"{[v.name for v in md.modelVariables if v.causality == 'input']}")

    # The master: fmpy loads the FMU's shared object; each sample, the plant's measurements go in,
    # one doStep of the design's dt, and u_cmd out to the plant, which holds it over the sample.
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(path, os.path.join(tmp, "unzipped"))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="r50", instanceName="pitch")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    plant, command = r50.Plant(dt=design.dt), r50.paper_command()
    y, q = plant.y
    u_fmu, theta = [], []
    n = round(duration / design.dt)
    for k in range(n):
        t = k * design.dt
        s.setReal([vr["y_com"], vr["y"], vr["ybar_1"]], [command(t), y, q])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=design.dt)
        u = s.getReal([vr["u_cmd"]])[0]
        u_fmu.append(u)
        theta.append(y)
        y, q = plant.step(u)
    s.terminate()
    s.freeInstance()

# The same loop with aofc_rt.Controller (sim.run's default backend).
ref = sim.run(design, duration=duration, command=command)
same = sum(a.hex() == float(b).hex() for a, b in zip(u_fmu, ref["delta_cmd"]))
print(f"FMU in the loop: {n} steps, peak theta {max(theta) / DEG:.3f} deg, theta at {duration:g} s "
      f"{theta[-1] / DEG:.4f} deg, last u_cmd {u_fmu[-1]!r} rad")
print(f"sim.run (aofc_rt.Controller): last u_cmd {float(ref['delta_cmd'][-1])!r} rad")
print(f"bit for bit: {same} of {n} commands identical")
if same != n:
    sys.exit("the FMU and aofc_rt.Controller differ")
