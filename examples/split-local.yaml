# Overlay: the default graph split in two on one host, the attention model on a "workstation"
# that dials the "car" over loopback. Run the two parts in two terminals (docs/remote.md):
#   gazeflow run dataflow.yaml -f examples/split-local.yaml --machine car
#   gazeflow run dataflow.yaml -f examples/split-local.yaml --machine workstation
# On two real machines, change `connect` to the car's address instead.
machines:
  workstation: {connect: tcp/127.0.0.1:7447}
nodes:
  - id: attention
    machine: workstation
