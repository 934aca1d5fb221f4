# The paper's Figs. 6-13 (PNG in the report, PDF beside it) and one GIF per scene.


rule fig06:
    input:
        lambda wildcards: figure_input("fig06"),
    output:
        png=report(
            "results/figures/fig06.png",
            caption="../report/fig06.rst",
            category="Box",
        ),
        pdf="results/figures/fig06.pdf",
    log:
        "results/logs/figures/fig06.log",
    conda:
        "../envs/lga.yaml"
    params:
        labels=lambda wildcards: figure_labels("fig06"),
        title="Box: particles spreading from the corner",
        panels=6,
    script:
        "../scripts/snapshots.py"


rule fig07:
    input:
        lambda wildcards: figure_input("fig07"),
    output:
        png=report(
            "results/figures/fig07.png",
            caption="../report/fig07.rst",
            category="Box",
        ),
        pdf="results/figures/fig07.pdf",
    log:
        "results/logs/figures/fig07.log",
    conda:
        "../envs/lga.yaml"
    script:
        "../scripts/entropy.py"


rule fig08:
    input:
        lambda wildcards: figure_input("fig08"),
    output:
        png=report(
            "results/figures/fig08.png",
            caption="../report/fig08.rst",
            category="Hopper",
        ),
        pdf="results/figures/fig08.pdf",
    log:
        "results/logs/figures/fig08.log",
    conda:
        "../envs/lga.yaml"
    params:
        labels=lambda wildcards: figure_labels("fig08"),
        title="Hopper: discharge through the funnel",
        panels=6,
    script:
        "../scripts/snapshots.py"


rule fig09:
    input:
        lambda wildcards: figure_input("fig09"),
    output:
        png=report(
            "results/figures/fig09.png",
            caption="../report/fig09.rst",
            category="Hopper",
        ),
        pdf="results/figures/fig09.pdf",
    log:
        "results/logs/figures/fig09.log",
    conda:
        "../envs/lga.yaml"
    params:
        window=10,
    script:
        "../scripts/outflow.py"


rule fig10:
    input:
        lambda wildcards: figure_input("fig10"),
    output:
        png=report(
            "results/figures/fig10.png",
            caption="../report/fig10.rst",
            category="Pipe",
        ),
        pdf="results/figures/fig10.pdf",
    log:
        "results/logs/figures/fig10.log",
    conda:
        "../envs/lga.yaml"
    params:
        labels=lambda wildcards: figure_labels("fig10"),
        title="Pipe: density waves in a periodic pipe",
        panels=8,
    script:
        "../scripts/snapshots.py"


rule fig11:
    input:
        lambda wildcards: figure_input("fig11"),
    output:
        png=report(
            "results/figures/fig11.png",
            caption="../report/fig11.rst",
            category="Pipe",
        ),
        pdf="results/figures/fig11.pdf",
    log:
        "results/logs/figures/fig11.log",
    conda:
        "../envs/lga.yaml"
    params:
        zoom=500,
    script:
        "../scripts/spacetime.py"


rule fig12:
    input:
        lambda wildcards: figure_input("fig12"),
    output:
        png=report(
            "results/figures/fig12.png",
            caption="../report/fig12.rst",
            category="Jamming",
        ),
        pdf="results/figures/fig12.pdf",
    log:
        "results/logs/figures/fig12.log",
    conda:
        "../envs/lga.yaml"
    params:
        labels=lambda wildcards: figure_labels("fig12"),
        title="Jamming: flowing and jammed states",
        panels=5,
    script:
        "../scripts/snapshots.py"


rule fig13:
    input:
        stats=lambda wildcards: figure_table("fig13", "stats"),
        critical=lambda wildcards: figure_table("fig13", "critical"),
    output:
        png=report(
            "results/figures/fig13.png",
            caption="../report/fig13.rst",
            category="Jamming",
        ),
        pdf="results/figures/fig13.pdf",
    log:
        "results/logs/figures/fig13.log",
    conda:
        "../envs/lga.yaml"
    params:
        confidence=config["confidence"],
    script:
        "../scripts/flow_density.py"


rule animation:
    input:
        animation_input,
    output:
        report(
            "results/animations/{name}.gif",
            caption="../report/animation.rst",
            category="Animations",
        ),
    log:
        "results/logs/animations/{name}.log",
    conda:
        "../envs/lga.yaml"
    shell:
        "lga animate {input} --out {output} > {log} 2>&1"
