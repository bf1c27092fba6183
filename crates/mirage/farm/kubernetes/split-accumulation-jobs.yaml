# One accumulation split by subframes across the pods of an Indexed Job, then merged by a second
# Job. Pod k (JOB_COMPLETION_INDEX = k) renders subframes k·CHUNK_SIZE onward into
# /shared/parts/part-<first> (`mirage run --subframes A..B --partial DIR`); `completions` must be
# ceil(SUBFRAMES / CHUNK_SIZE): 1024 subframes in chunks of 128 are 8. Kubernetes does not order
# Jobs, so start the merge once the partials are complete:
#
#   kubectl apply -f frames-job.yaml          # for its PersistentVolumeClaim mirage-shared
#   kubectl apply -f split-accumulation-jobs.yaml --selector step=partial
#   kubectl wait --for=condition=complete job/mirage-partials --timeout=24h
#   kubectl apply -f split-accumulation-jobs.yaml --selector step=merge
#
# Idempotent: a retried pod skips a partial whose manifest is present; the merge refuses
# partials of another graph, overlaps and gaps, and gives the unsplit run's outputs.
apiVersion: batch/v1
kind: Job
metadata:
  name: mirage-partials
  labels:
    step: partial
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: mirage
          image: registry.example.com/mirage:latest
          env:
            - name: GRAPH
              value: /shared/graphs/accum_motion_blur.ron
            - name: PARTS
              value: /shared/parts
            - name: SUBFRAMES
              value: "1024"
            - name: CHUNK_SIZE
              value: "128"
            - name: BACKEND
              value: auto
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              first=$(( JOB_COMPLETION_INDEX * CHUNK_SIZE ))
              last=$(( first + CHUNK_SIZE - 1 ))
              if [ "$last" -ge "$SUBFRAMES" ]; then last=$(( SUBFRAMES - 1 )); fi
              exec mirage run "$GRAPH" --subframes "$first..$last" --partial "$PARTS/part-$first" --backend "$BACKEND"
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: mirage-shared
---
apiVersion: batch/v1
kind: Job
metadata:
  name: mirage-merge
  labels:
    step: merge
spec:
  backoffLimit: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: mirage
          image: registry.example.com/mirage:latest
          env:
            - name: PARTS
              value: /shared/parts
            - name: OUT
              value: /shared/out
            - name: BACKEND
              value: auto
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              exec mirage merge "$PARTS"/part-* --out "$OUT" --backend "$BACKEND"
          volumeMounts:
            - name: shared
              mountPath: /shared
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: mirage-shared
