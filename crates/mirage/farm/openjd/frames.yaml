# Open Job Description job template: render a graph's frames FirstFrame..LastFrame in chunks of
# ChunkSize frames, one task per chunk (`mirage run --frames A..B`). Every task is idempotent: a
# frame whose files all exist is complete and skipped, so a retried or re-queued task finishes
# only what is missing and writes the same bytes an uninterrupted run would.
#
#   openjd check frames.yaml
#   openjd run frames.yaml -p Graph=graphs/accum_motion_blur.ron -p OutDir=out -p LastFrame=47
specificationVersion: 'jobtemplate-2023-09'
name: mirage frames {{Param.FirstFrame}}-{{Param.LastFrame}}
parameterDefinitions:
  - name: Graph
    description: The graph file to render.
    type: PATH
    objectType: FILE
    dataFlow: IN
  - name: OutDir
    description: Where the frames' files go (shared by every task).
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
  - name: FirstFrame
    type: INT
    default: 1
    minValue: 0
  - name: LastFrame
    type: INT
    default: 24
    minValue: 0
  - name: ChunkSize
    description: Frames per task.
    type: INT
    default: 8
    minValue: 1
  - name: Fps
    type: FLOAT
    default: 24
  - name: Backend
    type: STRING
    default: auto
    allowedValues: [auto, cpu, gpu]
  - name: Mirage
    description: The mirage binary on the worker.
    type: STRING
    default: mirage
steps:
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: ChunkStart
          type: INT
          range: "{{Param.FirstFrame}}-{{Param.LastFrame}}:{{Param.ChunkSize}}"
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Render}}"]
      embeddedFiles:
        - name: Render
          type: TEXT
          data: |
            set -euo pipefail
            first={{Task.Param.ChunkStart}}
            last=$(( first + {{Param.ChunkSize}} - 1 ))
            if (( last > {{Param.LastFrame}} )); then last={{Param.LastFrame}}; fi
            exec "{{Param.Mirage}}" run "{{Param.Graph}}" --frames "$first..$last" --fps "{{Param.Fps}}" --backend "{{Param.Backend}}" --out "{{Param.OutDir}}"
