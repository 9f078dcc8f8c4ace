# One pod per shard; JOB_COMPLETION_INDEX is 0-based, shards are 1-based.
apiVersion: batch/v1
kind: Job
metadata:
  name: gfmswing-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16
  template:
    spec:
      restartPolicy: OnFailure          # a restarted pod resumes its shard
      containers:
        - name: sweep
          image: gfmswing:latest        # any image with the gfmswing binary, cases/ and sweeps/
          workingDir: /opt/gfmswing
          command: ["sh", "-c"]
          args:
            - >-
              K=$((JOB_COMPLETION_INDEX + 1));
              exec gfmswing sweep sweeps/case-d-zl-zg-adaptive.toml
              --out /results/d-adaptive/shard-$K --shard $K/8 --threads 2 --resume
          env:
            - name: CI                  # no progress bar in the logs
              value: "true"
          resources:
            requests: { cpu: "2", memory: 512Mi }
            limits: { cpu: "2", memory: 1Gi }
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: gfmswing-results }
