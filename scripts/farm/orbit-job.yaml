# The seed's orbit as a Kubernetes Indexed Job: one shard of the sequence a
# pod, the pod's completion index to --shard (docs/farm.md). The frames go
# to a shared volume; `marcher join` makes the clip once the Job completes.
apiVersion: batch/v1
kind: Job
metadata:
  name: marcher-orbit
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: render
          image: marcher:latest
          env:
            - name: SHARDS
              value: "4"
            - name: FRAMES
              value: /frames
          command:
            - sh
            - -c
            - exec "${MARCHER:-marcher}" render --loop --fps "${FPS:-24}" --time 0 --width "${WIDTH:-640}" --height "${HEIGHT:-360}" --shard "${JOB_COMPLETION_INDEX}/${SHARDS}" --resume -o "${FRAMES}/orbit.png"
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: marcher-frames
