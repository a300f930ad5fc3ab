# A sharded `qftr sweep` as a Kubernetes Indexed Job: pod i runs shard i+1 of SHARDS into the
# shared volume. The scripts are the tested ones of examples/cluster (tests/cluster.rs runs
# them), mounted from a ConfigMap:
#
#   kubectl create configmap qftr-cluster-scripts \
#     --from-file=examples/cluster/run-shard.sh --from-file=examples/cluster/merge.sh
#   kubectl apply -f examples/cluster/kubernetes/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/qftr-sweep
#   kubectl apply -f examples/cluster/kubernetes/merge-job.yaml
#
# A pod that dies is retried alone (backoffLimitPerIndex); the other shards' folders are kept
# and the merge gives the same bytes. `completions` and SHARDS must agree.
apiVersion: batch/v1
kind: Job
metadata:
  name: qftr-sweep
spec:
  completionMode: Indexed
  completions: 10
  parallelism: 10
  # Per-index retries (Kubernetes >= 1.29): a failed shard is rerun, the others are not.
  backoffLimitPerIndex: 3
  # A replacement pod starts only once the failed one has stopped, so two pods never write the
  # same part at once.
  podReplacementPolicy: Failed
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          # Any image with bash and the qftr binary on the PATH (`cargo build --release`).
          image: registry.example.org/qftr:0.1.0
          command: ["bash", "-c", 'exec bash /scripts/run-shard.sh "$JOB_COMPLETION_INDEX"']
          env:
            - name: SHARDS
              value: "10"
            - name: OUT
              value: /shared/qftr/sweep
            - name: SWEEP_ARGS
              value: "--people 2,10,24,48,96,130 --group-size 1,6 --seeds 3"
            # qftr's jobs run on rayon threads (results do not depend on their number).
            - name: RAYON_NUM_THREADS
              valueFrom:
                resourceFieldRef:
                  resource: limits.cpu
                  divisor: "1"
          resources:
            requests: { cpu: "4", memory: 1Gi }
            limits: { cpu: "4", memory: 2Gi }
          volumeMounts:
            - { name: shared, mountPath: /shared }
            - { name: scripts, mountPath: /scripts, readOnly: true }
      volumes:
        # ReadWriteMany storage every pod sees (NFS, CephFS, EFS, Filestore, ...).
        - name: shared
          persistentVolumeClaim:
            claimName: qftr-shared
        - name: scripts
          configMap:
            name: qftr-cluster-scripts
