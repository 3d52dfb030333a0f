# Joins the 8 shards written by render-job.yaml into /data/basis.exr. Run it once that Job
# has completed (`kubectl wait --for=condition=complete job/relight-render`). The merge
# refuses parts of another render and names a missing or duplicated shard.
apiVersion: batch/v1
kind: Job
metadata:
  name: relight-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: relight:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              relight merge /data/parts/part_*.exr -o /data/basis.exr
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: relight-data
