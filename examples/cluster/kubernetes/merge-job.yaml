# The merge of a sharded sweep (after kubernetes/sweep-job.yaml completed; see there):
# `qftr merge` of /shared/qftr/sweep/part-1 .. part-10 into /shared/qftr/sweep/merged. It
# fails (exit 2, naming the folder) while a shard is missing.
apiVersion: batch/v1
kind: Job
metadata:
  name: qftr-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: registry.example.org/qftr:0.1.0
          command: ["bash", "/scripts/merge.sh"]
          env:
            - name: SHARDS
              value: "10"
            - name: OUT
              value: /shared/qftr/sweep
          resources:
            requests: { cpu: "1", memory: 512Mi }
          volumeMounts:
            - { name: shared, mountPath: /shared }
            - { name: scripts, mountPath: /scripts, readOnly: true }
      volumes:
        - name: shared
          persistentVolumeClaim:
            claimName: qftr-shared
        - name: scripts
          configMap:
            name: qftr-cluster-scripts
