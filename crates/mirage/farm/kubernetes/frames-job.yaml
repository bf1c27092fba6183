# A Kubernetes Indexed Job that renders frames FIRST_FRAME..LAST_FRAME of a graph in chunks of
# CHUNK_SIZE frames: pod k (JOB_COMPLETION_INDEX = k) renders frames FIRST_FRAME + k·CHUNK_SIZE
# onward, into the shared volume. `completions` must be the number of chunks,
# ceil((LAST_FRAME − FIRST_FRAME + 1) / CHUNK_SIZE): 48 frames in chunks of 8 are 6.
# Idempotent: a retried pod skips the frames its predecessor completed and writes the same bytes.
#
# You provide: an image with mirage and a Vulkan driver (Mesa's lavapipe, or a GPU's) or none
# (then use `--backend cpu`), and a ReadWriteMany volume holding the graph and its inputs.
#   kubectl apply -f frames-job.yaml
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mirage-shared
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 10Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: mirage-frames
spec:
  completionMode: Indexed
  completions: 6
  parallelism: 6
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
            - name: OUT
              value: /shared/out
            - name: FIRST_FRAME
              value: "0"
            - name: LAST_FRAME
              value: "47"
            - name: CHUNK_SIZE
              value: "8"
            - name: FPS
              value: "24"
            - name: BACKEND
              value: auto
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              first=$(( FIRST_FRAME + JOB_COMPLETION_INDEX * CHUNK_SIZE ))
              last=$(( first + CHUNK_SIZE - 1 ))
              if [ "$last" -gt "$LAST_FRAME" ]; then last=$LAST_FRAME; fi
              exec mirage run "$GRAPH" --frames "$first..$last" --fps "$FPS" --backend "$BACKEND" --out "$OUT"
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
