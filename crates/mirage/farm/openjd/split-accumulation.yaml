# Open Job Description job template: one accumulation split by subframes across tasks, then
# merged. Step Partial renders subframes 0..LastSubframe in chunks of ChunkSize, each task into a
# partial folder of its own under WorkDir (`mirage run --subframes A..B --partial DIR`); step
# Merge, which waits for all of them, adds the partials and finishes the graph
# (`mirage merge`): the same outputs as one unsplit run, to 1 ulp of f32 with a Kahan or
# Float64 buffer. Tasks are idempotent: a partial folder whose manifest is present is complete
# and skipped; the merge refuses partials of another graph, overlaps and gaps.
#
#   openjd check split-accumulation.yaml
#   openjd run split-accumulation.yaml --step Merge --run-dependencies \
#     -p Graph=g.ron -p WorkDir=parts -p OutDir=out -p LastSubframe=1023 -p ChunkSize=128
specificationVersion: 'jobtemplate-2023-09'
name: mirage split accumulation
parameterDefinitions:
  - name: Graph
    description: The graph file; every Accumulate in it is split alike.
    type: PATH
    objectType: FILE
    dataFlow: IN
  - name: WorkDir
    description: Where the partials go (shared by every task).
    type: PATH
    objectType: DIRECTORY
    dataFlow: INOUT
  - name: OutDir
    description: Where the merged outputs go.
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
  - name: LastSubframe
    description: The accumulation's subframe count minus one (63 for 64 subframes).
    type: INT
    minValue: 0
  - name: ChunkSize
    description: Subframes per task.
    type: INT
    default: 16
    minValue: 1
  - name: Backend
    type: STRING
    default: auto
    allowedValues: [auto, cpu, gpu]
  - name: Mirage
    description: The mirage binary on the worker.
    type: STRING
    default: mirage
steps:
  - name: Partial
    parameterSpace:
      taskParameterDefinitions:
        - name: ChunkStart
          type: INT
          range: "0-{{Param.LastSubframe}}:{{Param.ChunkSize}}"
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Partial}}"]
      embeddedFiles:
        - name: Partial
          type: TEXT
          data: |
            set -euo pipefail
            first={{Task.Param.ChunkStart}}
            last=$(( first + {{Param.ChunkSize}} - 1 ))
            if (( last > {{Param.LastSubframe}} )); then last={{Param.LastSubframe}}; fi
            exec "{{Param.Mirage}}" run "{{Param.Graph}}" --subframes "$first..$last" --partial "{{Param.WorkDir}}/part-$first" --backend "{{Param.Backend}}"
  - name: Merge
    dependencies:
      - dependsOn: Partial
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Merge}}"]
      embeddedFiles:
        - name: Merge
          type: TEXT
          data: |
            set -euo pipefail
            exec "{{Param.Mirage}}" merge "{{Param.WorkDir}}"/part-* --out "{{Param.OutDir}}" --backend "{{Param.Backend}}"
