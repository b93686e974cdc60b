description: "Machine bridge (added by `gazeflow run --machine NAME`, never written in a graph file). Sends this machine's outputs that nodes elsewhere read, and publishes other machines' outputs read here under their writers' own names, over zenoh."
inputs: {}
outputs: {}
params: {}
