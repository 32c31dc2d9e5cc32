apiVersion: 1
providers:
  - name: footfall
    type: file
    options:
      path: /var/lib/grafana/dashboards
