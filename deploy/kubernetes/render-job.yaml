# A sharded basis render as a Kubernetes Indexed Job: 8 pods, pod i renders shard i/8 of the
# scene into /data/parts/part_i.exr on a shared volume. A failed or evicted pod is retried
# (per index, `backoffLimitPerIndex`, Kubernetes ≥ 1.29; use `backoffLimit` on older
# clusters) and, thanks to --resume, continues from the tiles it had finished
# (/data/parts/part_i.exr.tiles/). When the Job completes, run merge-job.yaml.
#
# The volume: a ReadWriteMany claim `relight-data` holding the scene (and its meshes, maps,
# glTF files) under /data/scene/. Change `completions` and `parallelism` together with the
# `auto/8` below: a pod sees its index (JOB_COMPLETION_INDEX) but not the Job's completions.
apiVersion: batch/v1
kind: Job
metadata:
  name: relight-render
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: relight:latest   # built from deploy/Dockerfile; push it where the cluster pulls from
          command: ["/bin/sh", "-c"]
          args:
            - >-
              mkdir -p /data/parts &&
              relight render /data/scene/scene.toml --shard auto/8 --resume
              -o /data/parts/part_${JOB_COMPLETION_INDEX}.exr
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: relight-data
